// `segflux bench dem --quick` end to end: the CSV has the three quantities
// over growing prefixes, and its whole-series rows reproduce the DEM's own
// summary (computed by the dem library from the same series, independently of
// the bench's reading of run.h5).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace fs = std::filesystem;

namespace {
struct Row {
  double strain, cpu_s, mean, stderr_;
  long samples;
};

double summary_value(const fs::path& file, const std::string& key) {
  const toml::table t = toml::parse_file(file.string());
  const auto v = t[key].value<double>();
  if (!v) throw std::runtime_error(file.string() + ": no number '" + key + "'");
  return *v;
}
}  // namespace

TEST(BenchDemCli, QuickRunWritesCsvAndFigure) {
  const fs::path dir = fs::temp_directory_path() / ("segflux_bench_dem_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(SEGFLUX_BINARY_DIR) + "/segflux bench dem --quick -q -o '" + dir.string() +
                          "' > '" + dir.string() + ".log' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << dir.string() << ".log";
  std::ifstream f(dir / "dem_error_vs_cost.csv");
  ASSERT_TRUE(f) << "no dem_error_vs_cost.csv";
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "quantity,strain,cpu_s,mean,stderr,samples,blocks,reliable");
  std::map<std::string, std::vector<Row>> rows;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string q, cell;
    std::getline(ss, q, ',');
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 7u) << line;
    rows[q].push_back({v[0], v[1], v[2], v[3], static_cast<long>(v[4])});
  }
  ASSERT_EQ(rows.size(), 3u);
  for (const char* q : {"F_seg_spring", "F_seg_contact", "mu"}) {
    const auto& r = rows[q];
    ASSERT_GE(r.size(), 6u) << q;  // n_min = 16 samples, factors of sqrt(2), up to 2000 samples
    for (std::size_t i = 0; i < r.size(); ++i) {
      EXPECT_TRUE(std::isfinite(r[i].mean)) << q << " row " << i;
      EXPECT_TRUE(std::isfinite(r[i].stderr_) && r[i].stderr_ > 0) << q << " row " << i;
      EXPECT_GT(r[i].cpu_s, 0.0) << q << " row " << i;
      if (i > 0) {
        EXPECT_GT(r[i].strain, r[i - 1].strain) << q << " row " << i;
        EXPECT_GT(r[i].cpu_s, r[i - 1].cpu_s) << q << " row " << i;
        EXPECT_GT(r[i].samples, r[i - 1].samples) << q << " row " << i;
      }
    }
    // The whole series spans the measurement (20 strains in --quick, to one sample).
    EXPECT_NEAR(r.back().strain, 20.0, 0.02) << q;
    // (No assertion that the error shrinks with the prefix: on short prefixes block
    // averaging underestimates a slowly decorrelating series such as the trapped
    // intruder's height, and the quick cell is tiny.)
  }
  // The whole-series rows against the DEM's summary (block average of the same
  // series, dem/README.md "Estimators"): the same numbers to round-off.
  const fs::path seg = dir / "segregation" / "summary.toml", rh = dir / "rheology" / "summary.toml";
  const std::map<std::string, std::pair<fs::path, std::string>> ref{
      {"F_seg_spring", {seg, "F_seg_spring"}}, {"F_seg_contact", {seg, "F_seg_contact"}}, {"mu", {rh, "mu_wall"}}};
  for (const auto& [q, src] : ref) {
    const double m = summary_value(src.first, src.second), e = summary_value(src.first, src.second + "_err");
    EXPECT_NEAR(rows[q].back().mean, m, 1e-8 * std::fabs(m)) << q;
    EXPECT_NEAR(rows[q].back().stderr_, e, 1e-8 * e) << q;
  }
  ASSERT_TRUE(fs::exists(dir / "dem_error_vs_cost.png"));
  EXPECT_GT(fs::file_size(dir / "dem_error_vs_cost.png"), 5000u);
  fs::remove_all(dir);
}
