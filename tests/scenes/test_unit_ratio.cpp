// Acceptance (regression): at R = 1 (d_c = d) with a law that has exact_unit_ratio,
// the large grains are the bulk grains: F(μ, 1) = 1/φ(μ), G(μ, 1) = 0 and the
// intruder's weight cancel wherever the scene's ∂P/∂z is ρ φ(μ) g_z with the law's
// φ, so w = 0 to round-off and the steady profile stays uniform:
// c_max/c_min − 1 ≤ 1e-9.
//
// Every shipped scene (examples/scenes/*.toml) and the built-in default scene (its
// text read from cli/predict.cpp, so the test follows it), with the grain ratio set
// to 1, under builtin:paper and under a law file (format 2, written and read back)
// with another rheology (jop) and exact_unit_ratio = 1. Where each scene's ∂P/∂z
// comes from:
//   plane_shear, chute, vertical_chute: the momentum balance ∂P/∂z = ρ φ(I(|τ|/P)) g_z
//     with the law's rheology at the same point (scenes/src/mechanics.cpp): exact;
//   profile: the three-point finite difference of the CSV's P, and the CSV's own μ;
//     uniform only when the CSV is a flow curve of the law with a P that the finite
//     difference differentiates exactly. The shipped profile.csv is not (P linear, τ
//     constant: μ and so φ vary while ∂P/∂z is constant): its c_max/c_min − 1 is
//     printed, not asserted; a generated CSV at uniform μ (φ uniform, P linear) is.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "segflux/common/config.hpp"
#include "segflux/laws/law_set.hpp"
#include "segflux/scenes/profile_csv.hpp"
#include "segflux/scenes/scene.hpp"
#include "segflux/scenes/traits.hpp"
#include "segflux/solvers/steady.hpp"

using namespace segflux;
namespace fs = std::filesystem;

namespace {

std::string default_scene_text() {
  std::ifstream in(fs::path(SEGFLUX_SOURCE_DIR) / "cli" / "predict.cpp");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string src = ss.str();
  const std::string open = "kDefaultScene = R\"(";
  const auto a = src.find(open);
  const auto b = src.find(")\";", a);
  if (a == std::string::npos || b == std::string::npos) return "";
  return src.substr(a + open.size(), b - a - open.size());
}

// The scene of a TOML text with [grain] d_c = d.
scenes::SceneSpec unit_ratio_spec(const common::Document& doc, const fs::path& base) {
  const common::Section root = doc.root();
  const std::string kind = root.string("scene");
  const common::Section grain = root.table("grain");
  scenes::SceneSpec s;
  s.grain.d = grain.positive("d");
  s.grain.dc = s.grain.d;
  s.grain.rho = grain.positive("rho", 2500.0);
  if (auto g = root.optional_table("grid")) s.cells = static_cast<int>(g->integer("cells", 200));
  s.params = scenes::read_scene_params(kind, root.table(kind), base);
  return s;
}

double spread(const std::vector<double>& c) {
  const auto [lo, hi] = std::minmax_element(c.begin(), c.end());
  return *hi / *lo - 1.0;
}

double steady_spread(const scenes::SceneSpec& spec, const laws::LawSet& law, double* max_w_rel = nullptr) {
  const scenes::SceneResult r = scenes::build_scene(spec, law);
  const std::vector<double> c0(r.problem.cells(), 1.0);
  const solvers::SteadyResult st = solvers::solve_steady(r.problem, c0);
  if (max_w_rel) {  // |w| relative to the settling scale m g γ̇/(C_d μ P) at each face
    *max_w_rel = 0;
    const double m = spec.grain.rho * 3.14159265358979 * spec.grain.dc * spec.grain.dc / 4;
    for (std::size_t j = 0; j < r.faces.size(); ++j) {
      if (r.faces.gammadot[j] == 0.0) continue;
      const double scale = m * std::max(9.81, std::abs(r.gz)) * std::abs(r.faces.gammadot[j]) /
                           (laws::kProvisionalDragCd * r.faces.mu[j] * r.faces.P[j]);
      *max_w_rel = std::max(*max_w_rel, std::abs(r.faces.w[j]) / scale);
    }
  }
  return spread(st.c);
}

// Another law with the exact constraints: the paper's tables, a jop rheology, written
// as a format 2 law file and read back.
laws::LawSet other_exact_law() {
  laws::LawSet l = laws::paper_law_set();
  l.rheology.form = laws::RheologyForm::jop;
  l.rheology.mu_c = 0.28;  // the tables start at mu_c (below it the bulk does not flow)
  l.rheology.mu_2 = 0.7;
  l.rheology.I_0 = 0.2;  // I(0.485) = 0.19: inside the drag and diffusivity tables
  l.rheology.phi_c = 0.81;
  l.rheology.a_phi = 0.25;
  l.exact_unit_ratio = true;
  l.provenance.source = "test: paper tables, jop rheology, exact_unit_ratio";
  const fs::path dir = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "scenes" / "tmp";
  fs::create_directories(dir);
  const std::string p = (dir / "unit_ratio_jop.h5").string();
  laws::write_law_file(p, l);
  return laws::read_law_file(p);
}

}  // namespace

TEST(UnitRatio, EveryShippedSceneStaysUniformWithAnExactLaw) {
  const laws::LawSet& paper = laws::paper_law_set();
  const laws::LawSet other = other_exact_law();
  ASSERT_TRUE(other.exact_unit_ratio);
  std::vector<std::pair<std::string, fs::path>> files;
  for (const auto& e : fs::directory_iterator(fs::path(SEGFLUX_SOURCE_DIR) / "examples" / "scenes")) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".toml" && name.find(".answer.") == std::string::npos)
      files.emplace_back(name, e.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 6u);
  const std::string dflt = default_scene_text();
  ASSERT_NE(dflt.find("scene = \"plane_shear\""), std::string::npos) << "default scene not found in cli/predict.cpp";
  files.insert(files.begin(), {"<built-in default scene>", fs::path()});
  int checked = 0;
  for (const auto& [name, path] : files) {
    const common::Document doc =
        path.empty() ? common::Document::parse(dflt, name) : common::Document::load(path.string());
    const scenes::SceneSpec spec = unit_ratio_spec(doc, path.empty() ? fs::current_path() : path.parent_path());
    const bool profile = scenes::scene_kind(spec.params) == "profile";
    for (const auto& [lname, law] : {std::pair<std::string, const laws::LawSet*>{"builtin:paper", &paper},
                                     {"jop exact law file", &other}}) {
      double w_rel = 0;
      const double s = steady_spread(spec, *law, &w_rel);
      std::printf("[unit ratio] %-28s %-20s c_max/c_min - 1 = %.3g   max |w|/scale = %.3g\n", name.c_str(),
                  lname.c_str(), s, w_rel);
      if (profile) continue;  // not a flow curve of the law (see the file comment)
      EXPECT_LE(s, 1e-9) << name << " with " << lname;
      EXPECT_LE(w_rel, 1e-13) << name << " with " << lname;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2 * 6);  // the default scene and the five analytic example scenes, two laws each
}

// A profile scene can be exactly uniform when its CSV is a flow curve of the law that
// the finite difference differentiates exactly: μ uniform (τ = μ P), so φ = φ(μ) is
// uniform and P linear with ∂P/∂z = ρ φ g_z; γ̇ from the law's I(μ), with or
// without the φ column (generated from the law's φ).
TEST(UnitRatio, ProfileSceneOnTheLawsFlowCurveStaysUniform) {
  const fs::path dir = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "scenes" / "tmp";
  fs::create_directories(dir);
  for (const laws::LawSet* law : {&laws::paper_law_set()}) {
    const laws::Rheology& rh = law->rheology;
    for (const double mu : {0.33, 0.45}) {
      for (const bool with_phi : {false, true}) {
        const double rho = 2500.0, d = 1.5e-3, gz = -7.5, h = 0.05, P_top = 800.0;
        const double I = rh.I_of_mu(mu), phi = rh.phi(I);
        const fs::path csv = dir / ("unit_ratio_profile_" + std::to_string(with_phi) + ".csv");
        {
          std::ofstream out(csv);
          out.precision(17);
          out << (with_phi ? "z,P,tau,gammadot,phi\n" : "z,P,tau,gammadot\n");
          for (int k = 0; k <= 40; ++k) {
            const double z = h * k / 40.0, P = P_top - rho * phi * gz * (h - z);
            out << z << ',' << P << ',' << mu * P << ',' << I * std::sqrt(P / rho) / d;
            if (with_phi) out << ',' << phi;
            out << '\n';
          }
        }
        scenes::SceneSpec spec;
        spec.grain = {d, d, rho};
        spec.cells = 80;
        scenes::UserProfile p = scenes::read_profile_csv(csv.string());
        p.gz = gz;
        spec.params = p;
        double w_rel = 0;
        const double s = steady_spread(spec, *law, &w_rel);
        std::printf("[unit ratio] profile on the flow curve, mu = %.2f%s: c_max/c_min - 1 = %.3g\n", mu,
                    with_phi ? " (phi column)" : "", s);
        EXPECT_LE(s, 1e-9) << "mu = " << mu;
      }
    }
  }
}
