// make_law_file OUT.h5 [ARG...] — write the built-in paper law set to a law file,
// changed by each ARG:
//   F | G | drag | diffusivity   leave that table out ("a law file that has no G table")
//   T@R                          keep only the R row of table T (e.g. G@4: G calibrated at R = 4 only)
//   exact=0 | exact=1            the law's exact_unit_ratio (the paper law has 1)
//   noerrors                     no error anywhere: no rheology covariance or standard error,
//                                no smooth fits, every table's standard errors NaN
// The CLI tests use it to make such files with laws::write_law_file.
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "segflux/laws/law_set.hpp"

namespace {

void keep_row(std::optional<segflux::laws::Table>& slot, const std::string& name, double R) {
  if (!slot) throw std::invalid_argument("no table " + name);
  const segflux::laws::Table& t = *slot;
  const std::size_t nx = t.x().size();
  for (std::size_t k = 0; k < t.ratios().size(); ++k) {
    if (t.ratios()[k] != R) continue;
    auto row = [&](const auto& v) { return std::vector(v.begin() + k * nx, v.begin() + (k + 1) * nx); };
    slot = segflux::laws::Table(t.name(), t.x_name(), t.x(), {R}, row(t.values()), row(t.stderrs()),
                                row(t.counts()), t.ratio_interpolation(), t.ratio_independent());
    return;
  }
  throw std::invalid_argument("table " + name + " has no row R = " + std::to_string(R));
}

void strip_errors(segflux::laws::LawSet& l) {
  auto& r = l.rheology;
  r.covariance.clear();
  r.mu_c_err = r.b_err = r.mu_2_err = r.I_0_err = r.phi_c_err = r.a_phi_err = 0.0;
  l.fits.clear();
  for (auto* slot : {&l.F, &l.G, &l.drag, &l.diffusivity}) {
    if (!*slot) continue;
    const segflux::laws::Table& t = **slot;
    *slot = segflux::laws::Table(t.name(), t.x_name(), t.x(), t.ratios(), t.values(),
                                 std::vector<double>(t.values().size(), std::nan("")), t.counts(),
                                 t.ratio_interpolation(), t.ratio_independent());
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_law_file OUT.h5 [F|G|drag|diffusivity|T@R|exact=0|exact=1|noerrors ...]\n");
    return 2;
  }
  try {
    segflux::laws::LawSet l = segflux::laws::paper_law_set();
    std::string changes;
    for (int i = 2; i < argc; ++i) {
      const std::string t = argv[i];
      const auto at = t.find('@');
      if (t == "F") l.F.reset();
      else if (t == "G") l.G.reset();
      else if (t == "drag") l.drag.reset();
      else if (t == "diffusivity") l.diffusivity.reset();
      else if (t == "exact=0" || t == "exact=1") l.exact_unit_ratio = t == "exact=1";
      else if (t == "noerrors") strip_errors(l);
      else if (at != std::string::npos && (t.substr(0, at) == "F" || t.substr(0, at) == "G"))
        keep_row(t[0] == 'F' ? l.F : l.G, t.substr(0, at), std::stod(t.substr(at + 1)));
      else throw std::invalid_argument("unknown argument '" + t + "'");
      changes += " " + t;
    }
    l.provenance.source = "test law file: built-in law set without" + changes;
    l.provenance.command = "tests/cli/make_law_file";
    segflux::laws::write_law_file(argv[1], l);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_law_file: %s\n", e.what());
    return 1;
  }
  return 0;
}
