// `segflux force --mu M --ratio R --dc D --dpdz X --dtaudz Y [--laws FILE] [--clamp]`
//
// Eq. (3.3) of GFP 2016 at one local state:
//   F_seg = −(π d_c²/4) [F(μ, R) ∂P/∂z + G(μ, R) ∂|τ|/∂z]    [N, 2D unit depth; > 0 towards +z]
// Prints F_seg, its pressure and shear terms and the F, G used. A term whose
// gradient is exactly zero does not look up its table (so --dtaudz 0 works with
// a law file without G). F and G come from LawSet::F_at/G_at: with a law whose
// exact_unit_ratio is set, R = 1 gives F = 1/φ(μ), G = 0 from its rheology.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "segflux/laws/law_set.hpp"
#include "segflux/laws/segregation.hpp"

namespace segflux::cli {
namespace {

struct ForceOptions {
  double mu = 0, ratio = 0, dc = 0, dpdz = 0, dtaudz = 0;
  std::string laws;
  bool clamp = false;
};

std::string show(double v) {  // shortest text that reads back as v
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void check(const char* opt, double v, bool positive, bool non_negative) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(opt) + " " + show(v) + ": must be finite");
  if (positive && !(v > 0.0)) throw std::invalid_argument(std::string(opt) + " " + show(v) + ": must be > 0");
  if (non_negative && !(v >= 0.0)) throw std::invalid_argument(std::string(opt) + " " + show(v) + ": must be >= 0");
}

void force(const ForceOptions& o) {
  check("--mu", o.mu, false, true);
  check("--ratio", o.ratio, true, false);
  check("--dc", o.dc, true, false);
  check("--dpdz", o.dpdz, false, false);
  check("--dtaudz", o.dtaudz, false, false);
  const laws::LawSet laws = o.laws.empty() ? laws::default_law_set() : laws::load_law_set(o.laws);
  const laws::OutOfRange policy = o.clamp ? laws::OutOfRange::clamp : laws::OutOfRange::error;
  const double F = o.dpdz != 0.0 ? laws.F_at(o.mu, o.ratio, policy) : 0.0;
  const double G = o.dtaudz != 0.0 ? laws.G_at(o.mu, o.ratio, policy) : 0.0;
  const laws::SegregationForce f = laws::segregation_force(F, G, o.dc, o.dpdz, o.dtaudz);
  std::printf("segflux force: mu = %.6g, R = dc/d = %.6g, dc = %.6g m, dP/dz = %.6g Pa/m, d|tau|/dz = %.6g Pa/m\n",
              o.mu, o.ratio, o.dc, o.dpdz, o.dtaudz);
  std::printf("  laws: %s%s%s\n", laws.provenance.source.c_str(), laws.provisional ? " [PROVISIONAL]" : "",
              o.clamp ? " (out of range: clamp)" : "");
  const bool exact = laws.exact_at(o.ratio);
  if (o.dpdz != 0.0) std::printf("  F(mu, R) = %.10g%s\n", F, exact ? " (exact at R = 1: 1/phi(mu))" : "");
  else std::printf("  F(mu, R) not used (dP/dz = 0)\n");
  if (o.dtaudz != 0.0) std::printf("  G(mu, R) = %.10g%s\n", G, exact ? " (exact at R = 1)" : "");
  else std::printf("  G(mu, R) not used (d|tau|/dz = 0)\n");
  std::printf("  pressure term -(pi dc^2/4) F dP/dz     = %.10g N\n", f.pressure_term + 0.0);  // + 0.0: print 0, not -0
  std::printf("  shear term    -(pi dc^2/4) G d|tau|/dz = %.10g N\n", f.shear_term + 0.0);
  std::printf("  F_seg = %.10g N\n", f.total);
}

}  // namespace

void register_force(CLI::App& app) {
  auto o = std::make_shared<ForceOptions>();
  CLI::App* sub = app.add_subcommand("force", "Segregation force on one large grain from local state (GFP 2016 eq. 3.3)");
  sub->add_option("--mu", o->mu, "Local friction |tau|/P")->required();
  sub->add_option("--ratio", o->ratio, "Size ratio d_c/d")->required();
  sub->add_option("--dc", o->dc, "Intruder diameter d_c [m]")->required();
  sub->add_option("--dpdz", o->dpdz, "Pressure gradient dP/dz [Pa/m]")->required();
  sub->add_option("--dtaudz", o->dtaudz, "Gradient of the shear-stress modulus d|tau|/dz [Pa/m]")->required();
  sub->add_option("--laws", o->laws, "Law file (HDF5) or builtin:default | builtin:paper (GFP 2016 fits); default: builtin:default");
  sub->add_flag("--clamp", o->clamp, "Evaluate outside the calibrated mu range at the nearest edge instead of failing (never clamps the ratio)");
  sub->callback([o] { force(*o); });
}

}  // namespace segflux::cli
