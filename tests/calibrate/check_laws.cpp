// check_calibrated_laws LAWS.h5 [--same-as REF.h5] TABLE... — exit 0 when the law
// file a campaign wrote is usable: it reads back, every named table is present with
// finite values, every row has measured nodes (count > 0) whose standard errors are
// finite and > 0, and the rheology has finite parameters with errors > 0. With
// --same-as, the rheology and every named table must also equal REF's exactly
// (a re-fit of the same run summaries must give the same law; provenance aside).
// Used by the smoke tests (it checks the chain, not physical accuracy).
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <tuple>

#include "segflux/laws/law_set.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: check_calibrated_laws LAWS.h5 [--same-as REF.h5] [F] [G] [drag] [diffusivity]\n");
    return 2;
  }
  int bad = 0;
  auto fail = [&](const std::string& m) {
    std::fprintf(stderr, "check_calibrated_laws: %s: %s\n", argv[1], m.c_str());
    ++bad;
  };
  try {
    const segflux::laws::LawSet L = segflux::laws::read_law_file(argv[1]);
    int first = 2;
    std::optional<segflux::laws::LawSet> ref;
    if (argc > 3 && std::string(argv[2]) == "--same-as") {
      ref = segflux::laws::read_law_file(argv[3]);
      first = 4;
      const auto& a = L.rheology;
      const auto& b = ref->rheology;
      for (auto [n, x, y] : {std::tuple{"mu_c", a.mu_c, b.mu_c}, {"b", a.b, b.b}, {"phi_c", a.phi_c, b.phi_c},
                             {"a_phi", a.a_phi, b.a_phi}, {"mu_c_err", a.mu_c_err, b.mu_c_err}})
        if (x != y) fail(std::string("rheology ") + n + " = " + std::to_string(x) + ", reference " + std::to_string(y));
    }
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
    for (int k = first; k < argc; ++k) {
      const std::string name = argv[k];
      const segflux::laws::Table* t = nullptr;
      try {
        t = &L.require(name);
      } catch (const std::exception& ex) {
        fail(ex.what());
        continue;
      }
      if (ref) {
        try {
          const segflux::laws::Table& u = ref->require(name);
          if (t->x() != u.x() || t->ratios() != u.ratios() || t->values() != u.values() || t->counts() != u.counts())
            fail(name + ": differs from the reference (grid, ratios, values or counts)");
        } catch (const std::exception& ex) {
          fail(std::string("reference: ") + ex.what());
        }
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
