// What `segflux predict` writes: runs the built binary on a scene and reads
// profile.csv, profile.h5 and summary.toml back (README.md, segflux predict).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include <H5Cpp.h>
#include <toml++/toml.h>

#include "segflux/common/h5.hpp"

namespace {

namespace fs = std::filesystem;
namespace h5 = segflux::common::h5;

const std::string kSegflux = std::string(SEGFLUX_BINARY_DIR) + "/segflux";
const std::string kScene = std::string(SEGFLUX_SOURCE_DIR) + "/tests/cli/scenes/vertical_gravity.toml";
const std::string kExamples = std::string(SEGFLUX_SOURCE_DIR) + "/examples/scenes/";

// Runs cmd; its stdout goes to `out` when given.
int run(const std::string& cmd, const fs::path& out = "/dev/null") {
  const int st = std::system((cmd + " > " + out.string() + " 2>/dev/null").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// profile.csv's columns; c_steady is the last, so that the others keep their places.
enum Col { Z, C, P, TAU, MU, I, GAMMADOT, PHI, F_SEG, W, D, C_STEADY, NCOLS };

// Rows of profile.csv as numbers, after checking the header.
std::vector<std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D,c_steady");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::istringstream is(line);
    std::string cell;
    while (std::getline(is, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    EXPECT_EQ(r.size(), std::size_t{NCOLS}) << line;
    rows.push_back(r);
  }
  return rows;
}

bool negative_zero(double v) { return v == 0.0 && std::signbit(v); }

// Every float of a TOML tree that is −0, by its dotted key.
void negative_zeros(const toml::node& n, const std::string& key, std::vector<std::string>& found) {
  if (const auto* t = n.as_table())
    for (auto&& [k, v] : *t) negative_zeros(v, key.empty() ? std::string(k.str()) : key + "." + std::string(k.str()), found);
  else if (const auto* a = n.as_array())
    for (std::size_t i = 0; i < a->size(); ++i) negative_zeros(*a->get(i), key + "[" + std::to_string(i) + "]", found);
  else if (const auto* f = n.as_floating_point(); f && negative_zero(f->get()))
    found.push_back(key);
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
    EXPECT_EQ(rows[i][Z], z[i]);          // %.17g in the CSV round-trips exactly
    EXPECT_EQ(rows[i][C], ct[i]);         // with --transient, c is the transient c at T
    EXPECT_EQ(rows[i][C_STEADY], cs[i]);  // and the steady c is there too
    EXPECT_EQ(c[i], ct[i]);
  }
  // What c is, in both files.
  EXPECT_EQ(h5::read_string_attr(f, "c.meaning"), "transient at t_end = 1.5 s (implicit, from the initial profile)");
  // A 2D disk's force is per metre of depth (area π d_c²/4 per metre).
  for (const char* F : {"F_pressure", "F_shear", "F_seg"})
    EXPECT_EQ(h5::read_string_attr(f.openDataSet(F), "units"), "N/m (per metre of depth, 2D)") << F;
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
  EXPECT_EQ(s["c_meaning"].value_or(std::string()), h5::read_string_attr(f, "c.meaning"));
  EXPECT_EQ(s["bottom"].value_or(std::string()),
            "first cell (centre z = 0.0006 m), next to z = 0 m: the fixed bottom plate");
  EXPECT_EQ(s["top"].value_or(std::string()), "last cell (centre z = 0.0594 m), next to z = 0.06 m: the moving top plate");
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
  EXPECT_EQ(s["c_meaning"].value_or(std::string()), "steady state");
  EXPECT_EQ(h5::read_string_attr(f, "c.meaning"), "steady state");
  for (std::size_t i = 0; i < cs.size(); ++i) EXPECT_EQ(rows[i][C_STEADY], cs[i]);
  EXPECT_FALSE(s.contains("transient"));
}

TEST_F(PredictOutputs, TransientReportsTheRawValuesBeforeTheProjection) {
  // The transient's c is clipped at 0 and rescaled to the initial mass per region
  // (solvers/transient.hpp): mass_drift is after that (round-off), raw_mass_drift,
  // raw_min_c before, clipped_mass what the clipping removed. Both the own scheme
  // and CVODE (the fallback of the default, expm), and expm itself.
  for (const std::string method : {"implicit", "cvode", "expm"}) {
    const fs::path out = dir / method;
    ASSERT_EQ(run(kSegflux + " predict " + kScene + " -o " + out.string() + " --transient 1.5 --method " + method), 0);
    const toml::table s = toml::parse_file((out / "summary.toml").string());
    const auto* t = s["transient"].as_table();
    ASSERT_NE(t, nullptr);
    for (const char* k : {"mass_drift", "raw_mass_drift", "min_c", "raw_min_c", "clipped_mass"})
      ASSERT_TRUE((*t)[k].is_floating_point()) << method << ": [transient] " << k;
    const double raw = (*t)["raw_mass_drift"].value_or(-1.0), clipped = (*t)["clipped_mass"].value_or(-1.0);
    const double min_c = (*t)["min_c"].value_or(-1.0), raw_min = (*t)["raw_min_c"].value_or(std::numeric_limits<double>::quiet_NaN());
    EXPECT_TRUE(std::isfinite(raw) && raw >= 0.0) << method << ": raw_mass_drift = " << raw;
    // Round-off of the linear solves, eps·(D/Δz²)·Δt (transient.hpp): < 1e-8 even on
    // fine grids; 50 cells stay far below.
    EXPECT_LE(raw, 1e-8) << method;
    EXPECT_GE(clipped, 0.0) << method;
    EXPECT_TRUE(std::isfinite(raw_min)) << method;
    // Negatives stay below 10 (atol + rtol max c) (tests/solvers), max c here < 100.
    EXPECT_GE(raw_min, -10 * (1e-12 + 1e-6 * 100)) << method;
    if (raw_min < 0) {
      EXPECT_EQ(min_c, 0.0) << method << ": a clipped negative is 0";
      EXPECT_GT(clipped, 0.0) << method;
    } else {
      EXPECT_EQ(clipped, 0.0) << method;
      // only the rescaling by 1 ± raw_mass_drift (and its rounding, a few eps) separates them
      EXPECT_NEAR(min_c, raw_min, (raw + 4 * std::numeric_limits<double>::epsilon()) * raw_min) << method;
    }
    EXPECT_LE((*t)["mass_drift"].value_or(1.0), 1e-12) << method << ": after the projection: round-off";
    EXPECT_TRUE((*t)["projection"].is_string());
    // The counters are named for what they count (solvers/transient.hpp Counters): on this
    // linear problem only CVODE iterates (Newton: at least one iteration per step; its
    // linear solves are the tridiagonal solver's own count of calls, which on this run is
    // below CVODE's count of Newton iterations, 98 against 141: not explained yet, so only
    // bounds are asserted); the own scheme solves once per stage and never iterates; expm solves
    // one complex tridiagonal system per contour node and takes no Newton step.
    const auto count = [&](const char* k) { return (*t)[k].value_or(int64_t{-1}); };
    const int64_t steps = count("steps"), nli = count("nonlinear_iterations"), ls = count("linear_solves");
    ASSERT_GE(steps, 1) << method;
    ASSERT_GE(nli, 0) << method;
    ASSERT_GE(count("factorizations"), 0) << method;
    if (method == "cvode") {
      EXPECT_GE(nli, steps) << "cvode: a Newton iteration per step at least";
      EXPECT_GE(ls, 1) << "cvode: linear solves";
    } else {
      EXPECT_EQ(nli, 0) << method << ": no Newton iteration on a linear problem";
      EXPECT_GE(ls, steps) << method;
    }
  }
}

TEST_F(PredictOutputs, PlugCentresAndIsolatedCellsAreCountedApart) {
  // Horizontal gravity leaves a plug at the top. Cells whose centre is in it
  // (γ̇ = 0: diagnostics.plug_centres) and cells with plug faces on both sides
  // (which keep c0: steady.isolated_cells) differ by the plug's lowest cell: its
  // lower face flows, so it belongs to the flowing region (its c is that region's,
  // ~1e-19, not c0 = 1) although its γ̇ = w = D = 0.
  ASSERT_EQ(run(kSegflux + " predict " + kExamples + "plane_shear_horizontal.toml -o " + dir.string(), dir.string() + ".out"), 0);
  const auto rows = read_csv(dir / "profile.csv");
  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  const auto wf = h5::read_dataset(f, "w_faces"), Df = h5::read_dataset(f, "D_faces");
  const auto c0 = h5::read_dataset(f, "c_initial");
  const std::size_t n = rows.size();
  ASSERT_EQ(wf.size(), n - 1);
  // closed(j): face j (0 and n are the walls) passes nothing
  auto closed = [&](std::size_t j) { return j == 0 || j == n || (wf[j - 1] == 0.0 && Df[j - 1] == 0.0); };
  long centres = 0, isolated = 0, centres_flowing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool centre = rows[i][GAMMADOT] == 0.0, iso = closed(i) && closed(i + 1);
    centres += centre;
    isolated += iso;
    if (iso) {
      EXPECT_EQ(rows[i][C], c0[i]) << "an isolated cell keeps c0, cell " << i;
    }
    if (centre && !iso) {
      ++centres_flowing;
      EXPECT_EQ(rows[i][W], 0.0);
      EXPECT_EQ(rows[i][D], 0.0);
      EXPECT_LT(rows[i][C], 1e-6 * c0[i]) << "a plug centre of the flowing region takes its c, cell " << i;
    }
  }
  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  EXPECT_EQ(s["diagnostics"]["plug_centres"].value_or(int64_t{-1}), centres);
  EXPECT_EQ(s["steady"]["isolated_cells"].value_or(int64_t{-1}), isolated);
  EXPECT_FALSE(s["diagnostics"]["plug_cells"]) << "the ambiguous name is gone";
  EXPECT_GT(isolated, 0);
  EXPECT_EQ(centres_flowing, 1) << "the two counts must differ here, by the plug's lowest cell";
  const std::string note = s["steady"]["note"].value_or(std::string());
  EXPECT_NE(note.find(std::to_string(isolated) + " isolated cell(s) (plug faces on both sides)"), std::string::npos)
      << note;
  EXPECT_NE(slurp(dir.string() + ".out").find(std::to_string(isolated) + " isolated cell(s)"), std::string::npos);
  EXPECT_EQ(h5::read_double_attr(f, "diagnostics.plug_centres"), static_cast<double>(centres));
  fs::remove(dir.string() + ".out");
}

TEST_F(PredictOutputs, VerticalChuteSaysWhatBottomAndTopAre) {
  ASSERT_EQ(run(kSegflux + " predict " + kExamples + "vertical_chute.toml -o " + dir.string()), 0);
  const toml::table s = toml::parse_file((dir / "summary.toml").string());
  EXPECT_EQ(s["bottom"].value_or(std::string()), "first cell (centre z = 0.00025 m), next to z = 0 m: a wall");
  EXPECT_EQ(s["top"].value_or(std::string()), "last cell (centre z = 0.05975 m), next to z = 0.06 m: the other wall");
  H5::H5File f((dir / "profile.h5").string(), H5F_ACC_RDONLY);
  EXPECT_EQ(h5::read_string_attr(f, "bottom"), s["bottom"].value_or(std::string()));
  EXPECT_EQ(h5::read_string_attr(f, "top"), s["top"].value_or(std::string()));
}

TEST_F(PredictOutputs, NoNegativeZeroInAnyOutput) {
  // The vertical chute's plug has τ < 0 on one side of the centre: a signed γ̇ = sgn(τ)·0
  // was written "-0". Neither the CSV, profile.h5, summary.toml nor stdout may show one;
  // with a transient too (its stdout line and [transient] table).
  const fs::path scene = dir / "vc.toml";
  fs::create_directories(dir);
  std::ofstream(scene) << slurp(kExamples + "vertical_chute.toml") << "\n[solve]\nmethod = \"implicit\"\nt_end = 0.5\n";
  const fs::path out = dir / "out", text = dir / "stdout.txt";
  ASSERT_EQ(run(kSegflux + " predict " + scene.string() + " -o " + out.string(), text), 0);

  const auto rows = read_csv(out / "profile.csv");
  long tau_negative_plug = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    tau_negative_plug += rows[i][TAU] < 0.0 && rows[i][GAMMADOT] == 0.0;
    for (int k = 0; k < NCOLS; ++k) EXPECT_FALSE(negative_zero(rows[i][k])) << "profile.csv row " << i + 2 << " column " << k;
  }
  ASSERT_GT(tau_negative_plug, 0) << "the scene must have plug cells with tau < 0";
  // The text itself too (a "-0" field parses as −0, but say so by the text).
  const std::regex neg0("(^|[,\\s=(])-0(\\.0*)?([eE][-+]?[0-9]+)?($|[,\\s)])");
  const std::regex neg0_field("-0(\\.0*)?([eE][-+]?[0-9]+)?");
  std::istringstream csv(slurp(out / "profile.csv"));
  for (std::string line; std::getline(csv, line);) {
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) EXPECT_FALSE(std::regex_match(x, neg0_field)) << line;
  }

  H5::H5File f((out / "profile.h5").string(), H5F_ACC_RDONLY);
  for (const char* name : {"z", "c", "c_steady", "c_transient", "c_initial", "P", "tau", "mu", "I", "gammadot", "phi",
                           "dPdz", "dabstau_dz", "F_pressure", "F_shear", "F_seg", "w", "D", "u", "faces", "w_faces",
                           "D_faces"}) {
    const auto v = h5::read_dataset(f, name);
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_FALSE(negative_zero(v[i])) << "profile.h5 " << name << "[" << i << "]";
  }

  const toml::table s = toml::parse_file((out / "summary.toml").string());
  ASSERT_TRUE(s.contains("transient"));
  std::vector<std::string> found;
  negative_zeros(s, "", found);
  EXPECT_TRUE(found.empty()) << "summary.toml: " << found.front();
  const std::string summary = slurp(out / "summary.toml"), console = slurp(text);
  EXPECT_FALSE(std::regex_search(summary, neg0)) << summary;
  EXPECT_FALSE(std::regex_search(console, neg0)) << console;
  EXPECT_NE(console.find("transient (implicit"), std::string::npos) << console;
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
