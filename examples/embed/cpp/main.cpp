// Plane-shear layer with vertical gravity through the segflux C++ API: the same
// profile as examples/embed/c (see its header comment for the physics), with
// the law loaded as a segflux::laws::LawSet and evaluated cell by cell with
// segflux::flux::evaluate_local. Checks:
//   1. F_seg and w against eq. (3.3) with the paper's F(μ) at R = 4 and the
//      provisional C_d = 3π, to 1e-6 relative;
//   2. the law survives a write/read round trip through a law file exactly;
//   3. w > 0 everywhere: large grains rise (GFP 2016, vertical gravity);
//   4. R = 2 throws OutOfRangeError listing the calibrated ratios 1, 4.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <segflux/flux/local.hpp>
#include <segflux/laws/law_set.hpp>

int main() {
  using namespace segflux;
  constexpr double pi = std::numbers::pi;
  const double h = 0.06, P_h = 2000.0, mu_h = 0.5, gz = -9.81, phi = 0.8;
  const flux::Grain grain{1.5e-3, 6e-3, 2500.0};
  // the paper's law, so that the checks can use its published formulas
  // (laws::default_law_set() is the DEM-calibrated default)
  const laws::LawSet& law = laws::paper_law_set();
  const double tau = mu_h * P_h;
  constexpr int n = 21;
  std::vector<flux::LocalState> states;
  std::vector<flux::LocalFlux> out;
  std::printf("%10s %8s %10s %13s %13s %13s\n", "z [m]", "mu", "I", "F_seg [N]", "w [m/s]", "D [m2/s]");
  for (int i = 0; i < n; ++i) {
    const double z = h * i / (n - 1);
    flux::LocalState s;
    s.P = P_h + grain.rho * phi * std::abs(gz) * (h - z);
    s.dPdz = grain.rho * phi * gz;
    s.mu = tau / s.P;
    s.gammadot = law.rheology.I_of_mu(s.mu) * std::sqrt(s.P / grain.rho) / grain.d;
    s.gz = gz;
    states.push_back(s);
    out.push_back(flux::evaluate_local(law, grain, s));
    std::printf("%10.4f %8.4f %10.4e %13.6e %13.6e %13.6e\n", z, s.mu, out.back().I, out.back().F_seg, out.back().w,
                out.back().D);
  }
  int passed = 0;
  bool ok = true;
  for (int i = 0; i < n; ++i) {
    const flux::LocalState& s = states[i];
    const double F = 2.4 + 0.73 * std::exp(-(s.mu - 0.28) / 0.051);
    const double area = pi * grain.dc * grain.dc / 4.0;
    const double fseg = -area * F * s.dPdz;
    const double w = (fseg + grain.rho * area * gz) * s.gammadot / (3.0 * pi * s.mu * s.P);
    ok &= std::abs(out[i].F_seg - fseg) <= 1e-6 * std::abs(fseg) && std::abs(out[i].w - w) <= 1e-6 * std::abs(w);
  }
  std::printf("check 1 (eq. 3.3 and w against the formulas): %s\n", ok ? "ok" : "FAILED");
  passed += ok;

  const std::string file = (std::filesystem::temp_directory_path() / "segflux_embed_cpp_laws.h5").string();
  laws::write_law_file(file, law);
  const laws::LawSet back = laws::read_law_file(file);
  std::filesystem::remove(file);
  ok = true;
  for (int i = 0; i < n; ++i) ok &= flux::evaluate_local(back, grain, states[i]).w == out[i].w;
  std::printf("check 2 (law file round trip): %s\n", ok ? "ok" : "FAILED");
  passed += ok;

  ok = true;
  for (const auto& r : out) ok &= r.w > 0.0;
  std::printf("check 3 (w > 0: large grains rise): %s\n", ok ? "ok" : "FAILED");
  passed += ok;

  ok = false;
  try {
    flux::evaluate_local(law, flux::Grain{1.5e-3, 3e-3, 2500.0}, states[0]);
  } catch (const laws::OutOfRangeError& e) {
    ok = std::string(e.what()).find("1, 4") != std::string::npos;
    std::printf("R = 2: %s\n", e.what());
  }
  std::printf("check 4 (R = 2 refused): %s\n", ok ? "ok" : "FAILED");
  passed += ok;
  std::printf("segflux-embed-cpp: %d of 4 checks passed\n", passed);
  return passed == 4 ? 0 : 1;
}
