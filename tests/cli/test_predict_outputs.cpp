// What `segflux predict` writes: runs the built binary on a scene and reads
// profile.csv, profile.h5 and summary.toml back (README.md, segflux predict).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <H5Cpp.h>
#include <toml++/toml.h>

#include "segflux/common/h5.hpp"

namespace {

namespace fs = std::filesystem;
namespace h5 = segflux::common::h5;

const std::string kSegflux = std::string(SEGFLUX_BINARY_DIR) + "/segflux";
const std::string kScene = std::string(SEGFLUX_SOURCE_DIR) + "/tests/cli/scenes/vertical_gravity.toml";

int run(const std::string& cmd) {
  const int st = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// Rows of profile.csv as numbers, after checking the header.
std::vector<std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::istringstream is(line);
    std::string cell;
    while (std::getline(is, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    EXPECT_EQ(r.size(), 11u) << line;
    rows.push_back(r);
  }
  return rows;
}

class PredictOutputs : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("segflux_predict_outputs_" + std::to_string(::getpid()));
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(PredictOutputs, TransientRunWritesConsistentFiles) {
  ASSERT_EQ(run(kSegflux + " predict " + kScene + " -o " + dir.string() + " --transient 1.5 --method implicit"), 0);
  const auto rows = read_csv(dir / "profile.csv");
  ASSERT_EQ(rows.size(), 50u);

  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  const auto z = h5::read_dataset(f, "z"), c = h5::read_dataset(f, "c");
  const auto cs = h5::read_dataset(f, "c_steady"), ct = h5::read_dataset(f, "c_transient");
  ASSERT_EQ(z.size(), 50u);
  for (std::size_t i = 0; i < z.size(); ++i) {
    EXPECT_EQ(rows[i][0], z[i]);    // %.17g in the CSV round-trips exactly
    EXPECT_EQ(rows[i][1], ct[i]);   // with --transient, c is the transient c at T
    EXPECT_EQ(c[i], ct[i]);
  }
  EXPECT_EQ(h5::read_string_attr(f.openDataSet("P"), "units"), "Pa");
  EXPECT_EQ(h5::read_string_attr(f.openDataSet("w"), "units"), "m/s");
  // The scene actually used, defaults filled in: rho was not in the file.
  EXPECT_EQ(h5::read_double_attr(f, "scene.grain.rho"), 2500.0);
  EXPECT_EQ(h5::read_double_attr(f, "scene.plane_shear.P0"), 1600.0);
  EXPECT_EQ(h5::read_string_attr(f, "scene.solve.method"), "implicit");
  EXPECT_EQ(h5::read_double_attr(f, "scene.solve.t_end"), 1.5);
  EXPECT_EQ(h5::read_string_attr(f, "scene.laws.out_of_range"), "error");
  EXPECT_EQ(h5::read_double_attr(f, "laws.provisional"), 1.0);
  EXPECT_FALSE(h5::read_string_attr(f, "laws.source").empty());
  EXPECT_EQ(h5::read_string_attr(f, "laws.tables_used"), "F,drag,diffusivity");

  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  EXPECT_EQ(s["scene"].value_or(std::string()), "plane_shear");
  EXPECT_EQ(s["method"].value_or(std::string()), "implicit");
  EXPECT_EQ(s["provisional"].value_or(false), true);
  EXPECT_EQ(s["c_bottom"].value_or(-1.0), ct.front());
  EXPECT_EQ(s["c_top"].value_or(-1.0), ct.back());
  EXPECT_LE(s["mass_drift"].value_or(1.0), 1e-12);
  EXPECT_EQ(s["steady"]["c_top"].value_or(-1.0), cs.back());
  EXPECT_LE(s["steady"]["flux_residual"].value_or(1.0), 1e-12);
  EXPECT_GT(s["transient"]["steps"].value_or(int64_t{0}), 0);
  EXPECT_GT(s["transient"]["distance_to_steady_l1"].value_or(-1.0), 0.0);
  EXPECT_TRUE(s["steady"]["accuracy"].is_string());
  // Large grains rise in both: the transient is on its way to the steady state.
  EXPECT_GT(ct.back(), ct.front());
  EXPECT_GT(cs.back(), cs.front());
}

TEST_F(PredictOutputs, SteadyRunWritesSteadyConcentration) {
  ASSERT_EQ(run(kSegflux + " predict " + kScene + " -o " + dir.string()), 0);
  const auto rows = read_csv(dir / "profile.csv");
  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  const auto cs = h5::read_dataset(f, "c_steady");
  ASSERT_EQ(rows.size(), cs.size());
  for (std::size_t i = 0; i < cs.size(); ++i) EXPECT_EQ(rows[i][1], cs[i]);
  EXPECT_FALSE(f.nameExists("c_transient"));
  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  EXPECT_EQ(s["method"].value_or(std::string()), "steady");
  EXPECT_FALSE(s.contains("transient"));
}

TEST_F(PredictOutputs, FailedRunLeavesNoFiles) {
  // R = 3 is not calibrated (the default law has rows 1, 2, 4, 6 and does not
  // interpolate between them): the run fails after the directory exists.
  fs::create_directories(dir);
  const fs::path scene = dir / "r2.toml";
  std::ifstream in(kScene);
  std::stringstream text;
  text << in.rdbuf();
  std::string t = text.str();
  t.replace(t.find("ratio = 4"), 9, "ratio = 3");
  std::ofstream(scene) << t;
  EXPECT_NE(run(kSegflux + " predict " + scene.string() + " -o " + (dir / "out").string()), 0);
  EXPECT_FALSE(fs::exists(dir / "out" / "profile.csv"));
  EXPECT_FALSE(fs::exists(dir / "out" / "profile.h5"));
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.toml"));
}

}  // namespace
