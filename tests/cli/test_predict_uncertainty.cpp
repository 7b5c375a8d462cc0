// What `segflux predict --uncertainty` writes (docs/uncertainty.md): the band's datasets
// and attributes in profile.h5, its columns in profile.csv, [uncertainty] in summary.toml;
// a law without errors writes no band and says so.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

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
const std::string kChute = std::string(SEGFLUX_SOURCE_DIR) + "/examples/scenes/chute.toml";

int run(const std::string& cmd) {
  const int st = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream is(line);
  for (std::string cell; std::getline(is, cell, ',');) out.push_back(cell);
  return out;
}

class PredictUncertainty : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("segflux_predict_uncertainty_" + std::to_string(::getpid()));
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(PredictUncertainty, BandInEveryFile) {
  ASSERT_EQ(run(kSegflux + " predict " + kChute + " -o " + dir.string() + " --uncertainty 30 --seed 11"), 0);
  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  const auto z = h5::read_dataset(f, "z");
  const char* names[5] = {"c_p05", "c_p16", "c_p50", "c_p84", "c_p95"};
  std::vector<std::vector<double>> p;
  for (const char* n : names) {
    p.push_back(h5::read_dataset(f, n));
    ASSERT_EQ(p.back().size(), z.size()) << n;
    EXPECT_EQ(h5::read_string_attr(f.openDataSet(n), "units"), "1 (relative)");
  }
  for (std::size_t i = 0; i < z.size(); ++i)
    for (int q = 0; q < 4; ++q) EXPECT_LE(p[q][i], p[q + 1][i]) << names[q] << " cell " << i;
  EXPECT_EQ(h5::read_double_attr(f, "uncertainty.samples"), 30.0);
  EXPECT_EQ(h5::read_double_attr(f, "uncertainty.seed"), 11.0);
  EXPECT_EQ(h5::read_double_attr(f, "uncertainty.failed"), 0.0);
  EXPECT_EQ(h5::read_string_attr(f, "uncertainty.method"), "monte carlo over the law's errors");
  EXPECT_EQ(h5::read_string_attr(f, "uncertainty.quantity"), "steady state");
  EXPECT_EQ(h5::read_dataset(f, "sd_log_c_delta").size(), z.size());
  const double pe_h5 = h5::read_double_attr(f, "uncertainty.p_enriched_top");

  // profile.csv: the five columns after the existing twelve, the same numbers (%.17g round-trips)
  std::ifstream csv(dir / "profile.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D,c_steady,c_p05,c_p16,c_p50,c_p84,c_p95");
  for (std::size_t i = 0; std::getline(csv, line); ++i) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), 17u) << line;
    for (int q = 0; q < 5; ++q) EXPECT_EQ(std::strtod(cells[12 + q].c_str(), nullptr), p[q][i]);
  }

  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  const auto u = s["uncertainty"];
  EXPECT_EQ(u["samples"].value<int64_t>(), 30);
  EXPECT_EQ(u["seed"].value<int64_t>(), 11);
  EXPECT_EQ(u["failed"].value<int64_t>(), 0);
  EXPECT_GT(*u["sources"].value<int64_t>(), 0);
  EXPECT_EQ(u["first_failure"].value<std::string>(), "");
  EXPECT_GT(*u["wall_time_per_sample_s"].value<double>(), 0.0);
  const auto r = u["c_top_over_c_bottom"];
  EXPECT_LE(*r["p05"].value<double>(), *r["p16"].value<double>());
  EXPECT_LE(*r["p16"].value<double>(), *r["p50"].value<double>());
  EXPECT_LE(*r["p50"].value<double>(), *r["p84"].value<double>());
  EXPECT_LE(*r["p84"].value<double>(), *r["p95"].value<double>());
  EXPECT_TRUE(r["mean"].is_floating_point() && r["sd"].is_floating_point() && r["base"].is_floating_point());
  EXPECT_TRUE(u["z_cm"]["p50"].is_floating_point());
  const double pe = *u["p_enriched_top"].value<double>();
  EXPECT_EQ(pe, pe_h5);
  EXPECT_GE(pe, 0.0);
  EXPECT_LE(pe, 1.0);
  EXPECT_NEAR(*u["p_enriched_top_stderr"].value<double>(), std::sqrt(pe * (1 - pe) / 30), 1e-12);
  const auto d = u["delta"];
  EXPECT_GT(*d["sd_log_ratio"].value<double>(), 0.0);
  EXPECT_GT(*d["sd_z_cm"].value<double>(), 0.0);
  EXPECT_TRUE(d["agree"].is_boolean());
  EXPECT_FALSE(d["reason"].value<std::string>()->empty());
  const toml::array* dom = d["log_ratio"]["dominant"].as_array();
  ASSERT_NE(dom, nullptr);
  EXPECT_EQ(dom->size(), 5u);
  EXPECT_TRUE((*dom)[0].as_table()->contains("source"));
}

TEST_F(PredictUncertainty, TransientBandSaysSo) {
  ASSERT_EQ(run(kSegflux + " predict " + kChute + " -o " + dir.string() +
                " --transient 0.2 --method implicit --uncertainty 4"),
            0);
  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  EXPECT_EQ(h5::read_string_attr(f, "uncertainty.quantity").rfind("transient c at t_end = 0.2 s (implicit", 0), 0u);
  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  EXPECT_EQ(s["uncertainty"]["quantity"].value<std::string>()->rfind("transient c at t_end = 0.2 s", 0), 0u);
}

TEST_F(PredictUncertainty, NoErrorsNoBand) {
  // a law file with no error anywhere (make_law_file noerrors: builtin:paper stripped of any)
  fs::create_directories(dir);
  const std::string law = (dir / "no_errors.h5").string();
  ASSERT_EQ(run(std::string(SEGFLUX_BINARY_DIR) + "/tests/cli/make_law_file " + law + " noerrors"), 0);
  ASSERT_EQ(run(kSegflux + " predict " + kChute + " -o " + (dir / "out").string() + " --uncertainty --laws " + law), 0);
  const toml::table s = toml::parse_file((dir / "out" / "summary.toml").string());
  EXPECT_EQ(s["uncertainty"]["sources"].value<int64_t>(), 0);
  EXPECT_EQ(s["uncertainty"]["note"].value<std::string>(), "the law has no errors: no band");
  EXPECT_EQ(s["uncertainty"]["samples"].value<int64_t>(), 0);
  EXPECT_FALSE(s["uncertainty"]["c_top_over_c_bottom"]);
  H5::H5File f((dir / "out" / "profile.h5").string(), H5F_ACC_RDONLY);
  EXPECT_FALSE(f.nameExists("c_p50"));
  EXPECT_EQ(h5::read_string_attr(f, "uncertainty.note"), "the law has no errors: no band");
  std::ifstream csv(dir / "out" / "profile.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D,c_steady");
}

}  // namespace
