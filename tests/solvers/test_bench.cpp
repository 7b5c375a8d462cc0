// `segflux bench solvers --quick` end to end, and the bench's own reference helpers.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "work_precision.hpp"

namespace fs = std::filesystem;

// The Gauss–Legendre averages agree with the closed form for a linear exponent.
TEST(BenchHelpers, QuadratureAveragesMatchClosedForm) {
  const auto p = segflux::bench::problem_from(40, [](double) { return 0.0; }, [](double) { return 1.0; });
  const double q = 7.0;
  const auto quad = segflux::bench::averages_of_exp(p, [q](double z) { return q * z; });
  std::vector<double> exact(40, 0.0);
  segflux::bench::exp_profile_averages(p, 0.0, 1.0, q, 1.0, exact);
  EXPECT_LT(segflux::bench::rel_l1(p, quad, exact), 1e-14);
  EXPECT_GT(segflux::bench::rel_l1(p, quad, std::vector<double>(40, 1.0)), 0.1);
  // restrict_to averages groups of cells.
  const auto r = segflux::bench::restrict_to({1.0, 3.0, 5.0, 7.0}, 2);
  EXPECT_DOUBLE_EQ(r[0], 2.0);
  EXPECT_DOUBLE_EQ(r[1], 6.0);
}

TEST(BenchSolversCli, QuickRunWritesAllMethodsAndFigure) {
  const fs::path dir = fs::temp_directory_path() / ("segflux_bench_solvers_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(SEGFLUX_BINARY_DIR) + "/segflux bench solvers --quick -o '" +
                          dir.string() + "' > '" + dir.string() + ".log' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir.string() << ".log";
  std::ifstream f(dir / "work_precision.csv");
  ASSERT_TRUE(f) << "no work_precision.csv";
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header.rfind("method,scene,N,tolerance,error,wall_s,steps,rhs_evals,jac_evals", 0), 0u) << header;
  std::set<std::string> methods, ok_methods, scenes;
  std::string line;
  int rows = 0;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string method, scene;
    std::getline(ss, method, ',');
    std::getline(ss, scene, ',');
    methods.insert(method);
    scenes.insert(scene);
    if (line.find(",ok,") != std::string::npos) ok_methods.insert(method);
    ++rows;
  }
  const std::set<std::string> all{"implicit", "cvode", "arkode-imex", "dopri5", "rosenbrock4", "expm"};
  EXPECT_EQ(methods, all);
  EXPECT_EQ(ok_methods, all);  // every method succeeds on at least one run
  EXPECT_EQ(scenes.size(), 3u);
  EXPECT_GE(rows, 6 * 3 * 2 * 2);
  EXPECT_TRUE(fs::exists(dir / "convergence.csv"));
  EXPECT_TRUE(fs::exists(dir / "work_precision.png"));
  EXPECT_GT(fs::file_size(dir / "work_precision.png"), 1000u);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

// `--cost --quick --export`: the cost table of expm, cvode (tridiagonal and band)
// and implicit on the default scene and the chute, and the problems as text.
TEST(BenchSolversCli, QuickCostRunWritesTableAndProblems) {
  const fs::path dir = fs::temp_directory_path() / ("segflux_bench_cost_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(SEGFLUX_BINARY_DIR) + "/segflux bench solvers --cost --quick -o '" +
                          dir.string() + "' --export '" + (dir / "problems").string() + "' > '" + dir.string() +
                          ".log' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir.string() << ".log";
  std::ifstream f(dir / "cost.csv");
  ASSERT_TRUE(f) << "no cost.csv";
  std::string header, line;
  std::getline(f, header);
  EXPECT_EQ(header.rfind("scene,kind,N,t_end,method,rtol,atol,error,wall_s", 0), 0u) << header;
  std::set<std::string> methods;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string field;
    for (int k = 0; k < 5; ++k) std::getline(ss, field, ',');
    if (line.find(",ok") != std::string::npos) methods.insert(field);
  }
  EXPECT_EQ(methods, (std::set<std::string>{"expm", "cvode", "cvode-band", "implicit"}));
  for (const char* p : {"chute_short_50.txt", "chute_long_50.txt", "plane_shear_short_50.txt"})
    EXPECT_TRUE(fs::exists(dir / "problems" / p)) << p;
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}
