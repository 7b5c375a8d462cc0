// check_calibrated_laws LAWS.h5 TABLE... — exit 0 when the law file a campaign
// wrote is usable: it reads back, every named table is present with finite
// values, every row has measured nodes (count > 0) whose standard errors are
// finite and > 0, and the rheology has finite parameters with errors > 0.
// Used by the smoke tests (it checks the chain, not physical accuracy).
#include <cmath>
#include <cstdio>
#include <string>

#include "segflux/laws/law_set.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: check_calibrated_laws LAWS.h5 [F] [G] [drag] [diffusivity]\n");
    return 2;
  }
  int bad = 0;
  auto fail = [&](const std::string& m) {
    std::fprintf(stderr, "check_calibrated_laws: %s: %s\n", argv[1], m.c_str());
    ++bad;
  };
  try {
    const segflux::laws::LawSet L = segflux::laws::read_law_file(argv[1]);
    const auto& R = L.rheology;
    struct P {
      const char* name;
      double v, e;
    };
    for (const P& p : {P{"mu_c", R.mu_c, R.mu_c_err}, P{"phi_c", R.phi_c, R.phi_c_err}, P{"a_phi", R.a_phi, R.a_phi_err}}) {
      const char* name = p.name;
      const double v = p.v, e = p.e;
      if (!std::isfinite(v) || !(e > 0) || !std::isfinite(e))
        fail(std::string("rheology ") + name + " = " + std::to_string(v) + " +- " + std::to_string(e));
    }
    for (int k = 2; k < argc; ++k) {
      const std::string name = argv[k];
      const segflux::laws::Table* t = nullptr;
      try {
        t = &L.require(name);
      } catch (const std::exception& ex) {
        fail(ex.what());
        continue;
      }
      const std::size_t nx = t->x().size();
      for (std::size_t r = 0; r < t->ratios().size(); ++r) {
        int measured = 0;
        for (std::size_t i = 0; i < nx; ++i) {
          const std::size_t j = r * nx + i;
          if (!std::isfinite(t->values()[j])) fail(name + ": value[" + std::to_string(j) + "] not finite");
          if (t->counts()[j] > 0) {
            ++measured;
            if (!(t->stderrs()[j] > 0) || !std::isfinite(t->stderrs()[j]))
              fail(name + ": stderr[" + std::to_string(j) + "] = " + std::to_string(t->stderrs()[j]) +
                   " at a measured node");
          }
        }
        if (!measured) fail(name + ": row R = " + std::to_string(t->ratios()[r]) + " has no measured node");
      }
      std::printf("%s: %zu row(s) x %zu nodes, x in [%g, %g]\n", name.c_str(), t->ratios().size(), nx, t->x_min(),
                  t->x_max());
    }
    std::printf("rheology: mu_c = %.4f +- %.4f, phi_c = %.4f +- %.4f; provisional = %d\n", R.mu_c, R.mu_c_err,
                R.phi_c, R.phi_c_err, L.provisional ? 1 : 0);
  } catch (const std::exception& ex) {
    fail(ex.what());
  }
  return bad ? 1 : 0;
}
