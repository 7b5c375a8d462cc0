#include "segflux/calibrate/calibrate.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

#include "segflux/common/output.hpp"
#include "segflux/laws/segregation.hpp"

namespace segflux::calibrate {

namespace fs = std::filesystem;

std::string to_string(GravityKind k) {
  switch (k) {
    case GravityKind::none: return "none";
    case GravityKind::vertical: return "vertical";
    case GravityKind::horizontal: return "horizontal";
    case GravityKind::inclined: return "inclined";
  }
  return "?";
}

GravityKind classify_gravity(double gx, double gz, double g_zero) {
  const bool x = std::fabs(gx) > g_zero, z = std::fabs(gz) > g_zero;
  return x && z ? GravityKind::inclined : x ? GravityKind::horizontal : z ? GravityKind::vertical : GravityKind::none;
}

namespace {
std::optional<double> number(const toml::node* n) {
  if (!n) return std::nullopt;
  if (auto i = n->value_exact<int64_t>()) return static_cast<double>(*i);
  if (auto d = n->value_exact<double>()) return *d;
  return std::nullopt;
}
std::string num(double v) {
  std::ostringstream os;
  os.precision(8);
  os << v;
  return os.str();
}
}  // namespace

RunRecord read_run(const fs::path& dir, const std::string& name, const std::string& sweep) {
  const fs::path file = dir / "summary.toml";
  RunRecord r;
  r.dir = dir;
  r.name = name.empty() ? dir.filename().string() : name;
  r.sweep = sweep;
  r.summary = dem::read_summary(file.string());
  const toml::table& cfg = r.flow().config;
  if (const toml::array* g = cfg.at_path("cell.gravity").as_array(); g && g->size() == 2) {
    r.gx = number(g->get(0)).value_or(0.0);
    r.gz = number(g->get(1)).value_or(0.0);
  }
  r.ratio = number(cfg.at_path("intruder.diameter_d").node()).value_or(0.0);
  r.d = number(cfg.at_path("material.d").node()).value_or(r.d);
  r.rho = number(cfg.at_path("material.rho").node()).value_or(r.rho);
  r.P0 = number(cfg.at_path("cell.P0").node()).value_or(NAN);
  r.V = number(cfg.at_path("cell.V").node()).value_or(NAN);
  if ((r.as<dem::SegregationSummary>() || r.as<dem::DragSummary>()) && !(r.ratio > 0))
    throw std::runtime_error(file.string() + ": key 'config.intruder.diameter_d' missing or <= 0 for a " +
                             r.experiment() + " run");
  return r;
}

CalibrationResult calibrate_runs(const std::vector<RunRecord>& runs, const FitOptions& fit) {
  CalibrationResult res;
  res.uses.resize(runs.size());
  laws::LawSet& L = res.laws;
  L.rheology = laws::paper_law_set().rheology;  // replaced by the fit when there are rheology runs
  std::vector<std::string> provisional;
  // --- rheology
  std::vector<RheologyPoint> rp;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = runs[i];
    if (!r.as<dem::RheologySummary>()) continue;
    const dem::FlowSummary& f = r.flow();
    RunUse& u = res.uses[i];
    u.role = "rheology";
    if (classify_gravity(r.gx, r.gz, fit.g_zero) != GravityKind::none) {
      u.status = "gravity != 0: profiles only";
      continue;
    }
    const double I = f.I;
    if (!(I > fit.I_min && I < fit.I_max)) {
      u.status = "I = " + num(I) + " outside I_range";
      continue;
    }
    const double mu = fit.rheology_mu_bulk ? f.mu_bulk : f.mu;
    const double mu_err = fit.rheology_mu_bulk ? f.mu_bulk_err : f.mu_err, phi_err = f.phi_err;
    if (!(mu_err > 0) || !(phi_err > 0)) {
      u.status = "no positive mu_err/phi_err";
      res.notes.push_back("run " + r.name + ": rheology point without errors (mu_err = " + num(mu_err) +
                          ", phi_err = " + num(phi_err) + "), not fitted");
      continue;
    }
    u.status = "used";
    rp.push_back({I, f.I_err, mu, mu_err, f.phi, phi_err, r.name});
  }
  res.rheology_mu_column = fit.rheology_mu_bulk ? "mu_bulk" : "mu";
  double mu_c = fit.mu_c_fallback;
  if (!rp.empty()) {
    res.rheology = fit_rheology(rp, fit.rheology_form);
    L.rheology = res.rheology->rheology;
    mu_c = L.rheology.mu_c;
  } else {
    provisional.push_back("rheology (no g = 0 rheology runs in the campaign: the built-in provisional fit)");
  }
  // --- segregation
  std::vector<TablePoint> Fp, Gp, Cp, Ap;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = runs[i];
    RunUse& u = res.uses[i];
    if (const auto* seg = r.as<dem::SegregationSummary>()) {
      const double e1 = seg->F_seg_spring_err, e2 = seg->F_seg_contact_err;
      switch (fit.estimator) {
        case Estimator::spring: u.F_seg = seg->F_seg_spring, u.F_seg_err = e1; break;
        case Estimator::contact: u.F_seg = seg->F_seg_contact, u.F_seg_err = e2; break;
        case Estimator::mean:
          // both come from the same trajectory: errors taken as fully correlated
          u.F_seg = 0.5 * (seg->F_seg_spring + seg->F_seg_contact), u.F_seg_err = 0.5 * (e1 + e2);
          break;
      }
      const GravityKind k = classify_gravity(r.gx, r.gz, fit.g_zero);
      const double dc = r.ratio * r.d, mu = seg->mu;
      if (k == GravityKind::none) {
        u.role = "zero-g", u.status = "check only (F_seg should vanish)";
        res.notes.push_back("g = 0 run " + r.name + ": F_seg = " + num(u.F_seg) + " +- " + num(u.F_seg_err) +
                            " N (" + num(std::fabs(u.F_seg) / u.F_seg_err) + " standard errors from 0)");
        continue;
      }
      // distance of the intruder centre from the nearer wall surface, in d
      const double zh = seg->z_mean_over_h, gap = seg->gap;
      const double wall_d = std::min(zh, 1.0 - zh) * gap / r.d;
      const bool near_wall = fit.wall_distance_d > 0 && std::isfinite(wall_d) && wall_d < fit.wall_distance_d;
      const std::string wall_why =
          "intruder " + num(wall_d) + " d from a wall (< wall_distance_d = " + num(fit.wall_distance_d) + "): discarded";
      if (k == GravityKind::inclined) {
        u.role = "additivity", u.status = near_wall ? wall_why : "check of eq. 3.3";
        continue;
      }
      u.role = k == GravityKind::vertical ? "F" : "G";
      double grad = k == GravityKind::vertical ? seg->dPdz : seg->dtaudz;
      double grad_err = k == GravityKind::vertical ? seg->dPdz_err : seg->dtaudz_err;
      if (!std::isfinite(grad_err)) grad_err = 0;
      if (fit.gradients == Gradients::balance) {
        const double phi = seg->phi, phi_err = std::isfinite(seg->phi_err) ? seg->phi_err : 0.0;
        const double g = k == GravityKind::vertical ? r.gz : std::fabs(r.gx);
        // vertical: ∂P/∂z = ρφg_z; horizontal: ∂|τ|/∂z = ±ρφ|g_x|, the sign the DEM measured
        const double s = k == GravityKind::vertical ? 1.0 : (grad < 0 ? -1.0 : 1.0);
        grad = s * r.rho * phi * g;
        grad_err = r.rho * std::fabs(g) * phi_err;
      }
      u.grad = grad, u.grad_err = grad_err;
      if (near_wall) {
        u.status = wall_why;
        continue;
      }
      if (!(mu >= mu_c)) {
        u.status = "mu = " + num(mu) + " < mu_c = " + num(mu_c) + ": discarded";
        continue;
      }
      if (!(std::isfinite(u.F_seg) && std::isfinite(grad) && grad != 0 && u.F_seg_err > 0)) {
        u.status = "non-finite F_seg/gradient or zero error: discarded";
        res.notes.push_back("run " + r.name + ": F_seg = " + num(u.F_seg) + " +- " + num(u.F_seg_err) +
                            ", gradient = " + num(grad) + ": not used");
        continue;
      }
      const ScaledForce s = scaled_force(u.F_seg, u.F_seg_err, dc, grad, grad_err);
      u.scaled = s.value, u.scaled_err = s.err, u.status = "used";
      (k == GravityKind::vertical ? Fp : Gp).push_back({mu, r.ratio, s.value, s.err, r.name});
    } else if (const auto* drag = r.as<dem::DragSummary>()) {
      u.role = "drag";
      const double v = drag->C_d, e = drag->C_d_err, I = drag->I;
      if (!(std::isfinite(v) && e > 0 && I > 0)) {
        u.status = "non-finite C_d or zero error: discarded";
        continue;
      }
      u.scaled = v, u.scaled_err = e;
      // C_d > 0 by construction (drag opposes the motion); a run whose C_d is not
      // positive by at least one standard error did not resolve the intruder's drift
      // relative to the bulk (ξ = F/⟨v⟩ with ⟨v⟩ ≈ 0 ± noise) and says nothing.
      if (!(v > fit.drag_significance * e)) {
        u.status = "C_d = " + num(v) + " +- " + num(e) + " not resolved (C_d <= " + num(fit.drag_significance) +
                   " x its error): discarded";
        res.notes.push_back("drag run " + r.name + ": " + u.status);
        continue;
      }
      u.status = "used";
      Cp.push_back({I, r.ratio, v, e, r.name});
    } else if (const auto* diff = r.as<dem::DiffusionSummary>()) {
      u.role = "diffusion";
      const double v = diff->a, e = diff->a_err, I = diff->I;
      if (!(std::isfinite(v) && e > 0 && I > 0)) {
        u.status = "non-finite a or zero error: discarded";
        continue;
      }
      u.status = "used";
      Ap.push_back({I, 1.0, v, e, r.name});
    } else if (u.role.empty()) {
      u.role = "unused";
    }
  }
  int unsteady = 0;
  for (std::size_t i = 0; i < runs.size(); ++i)
    unsteady += runs[i].flow().steady == false && res.uses[i].status == "used";
  if (unsteady)
    res.notes.push_back(std::to_string(unsteady) + " fitted run(s) were not found steady by the DEM (steady = false)");
  const auto interp = fit.ratio_interpolation;
  std::vector<std::string> unbuilt;
  auto build = [&](const char* name, const char* xname, const std::vector<TablePoint>& p,
                   const std::vector<double>& edges, BinCentre c, bool indep) -> std::optional<laws::Table> {
    res.table_points[name] = static_cast<int>(p.size());
    if (p.empty()) return std::nullopt;
    BinnedTable b;
    try {
      b = bin_table(name, xname, p, edges, c, interp, indep);
    } catch (const std::invalid_argument& e) {
      // e.g. a partial campaign with runs in one bin: the table is left out, and said so
      res.notes.push_back(std::string("table ") + name + " left out: " + e.what());
      unbuilt.push_back(std::string(name) + " absent (" + e.what() + ")");
      res.table_points[name] = 0;
      return std::nullopt;
    }
    if (b.used < static_cast<int>(p.size()))
      res.notes.push_back(std::string("table ") + name + ": " + std::to_string(p.size() - b.used) +
                          " run(s) outside the bin edges, not used");
    int filled = 0;
    for (double m : b.measured_mask) filled += m == 0;
    if (filled)
      res.notes.push_back(std::string("table ") + name + ": " + std::to_string(filled) +
                          " node(s) without runs filled from the reference row (count = 0, stderr = NaN)");
    res.table_points[name] = b.used;
    return b.table;
  };
  // [fit] extend_mu / extend_I: edge nodes added at the ends of the range, holding the
  // nearest node's value (count = 0, stderr = NaN); the law stays provisional there.
  auto extend = [&](std::optional<laws::Table>& t, const std::array<double, 2>& range) {
    if (!t || !(range[1] > range[0])) return;
    const laws::Table& a = *t;
    const bool lo = range[0] < a.x_min(), hi = range[1] > a.x_max();
    if (!lo && !hi) return;
    const std::size_t nx = a.x().size(), nr = a.ratios().size(), mx = nx + lo + hi;
    std::vector<double> x, v(nr * mx), e(nr * mx, NAN);
    std::vector<int> n(nr * mx, 0);
    if (lo) x.push_back(range[0]);
    x.insert(x.end(), a.x().begin(), a.x().end());
    if (hi) x.push_back(range[1]);
    for (std::size_t k = 0; k < nr; ++k)
      for (std::size_t i = 0; i < mx; ++i) {
        const std::size_t j = lo ? (i == 0 ? 0 : i - 1) : i;  // the measured node this one copies
        const std::size_t src = k * nx + std::min(nx - 1, j);
        v[k * mx + i] = a.values()[src];
        const bool edge = (lo && i == 0) || (hi && i == mx - 1);
        if (!edge) e[k * mx + i] = a.stderrs()[src], n[k * mx + i] = a.counts()[src];
      }
    std::ostringstream os;
    os << a.name() << ": constant extrapolation of the measured edge nodes to " << a.x_name() << " in [" << num(range[0])
       << ", " << num(a.x_min()) << ") and (" << num(a.x_max()) << ", " << num(range[1]) << "] (extend_" << a.x_name()
       << ")";
    provisional.push_back(os.str());
    t = laws::Table(a.name(), a.x_name(), std::move(x), a.ratios(), std::move(v), std::move(e), std::move(n),
                    a.ratio_interpolation(), a.ratio_independent());
  };
  L.F = build("F", "mu", Fp, fit.mu_edges, BinCentre::arithmetic, false);
  L.G = build("G", "mu", Gp, fit.mu_edges, BinCentre::arithmetic, false);
  L.drag = build("drag", "I", Cp, fit.I_edges, BinCentre::geometric, false);
  L.diffusivity = build("diffusivity", "I", Ap, fit.I_edges, BinCentre::geometric, true);
  extend(L.F, fit.extend_mu);
  extend(L.G, fit.extend_mu);
  extend(L.drag, fit.extend_I);
  extend(L.diffusivity, fit.extend_I);
  if (!L.F && Fp.empty()) provisional.push_back("F absent (no vertical-gravity segregation runs)");
  if (!L.G && Gp.empty()) provisional.push_back("G absent (no horizontal-gravity segregation runs)");
  if (!L.drag && Cp.empty()) provisional.push_back("drag absent (no drag runs)");
  if (!L.diffusivity && Ap.empty()) provisional.push_back("diffusivity absent (no diffusion runs)");
  provisional.insert(provisional.end(), unbuilt.begin(), unbuilt.end());
  L.provisional = !provisional.empty();
  for (std::size_t i = 0; i < provisional.size(); ++i) L.provisional_parts += (i ? "; " : "") + provisional[i];
  // --- additivity (fig. 5): every segregation run with gravity, against eq. (3.3)
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = runs[i];
    const auto* seg = r.as<dem::SegregationSummary>();
    if (!seg) continue;
    const GravityKind k = classify_gravity(r.gx, r.gz, fit.g_zero);
    if (k == GravityKind::none) continue;
    if (res.uses[i].status.find("from a wall") != std::string::npos) continue;  // near-wall runs: not a check
    AdditivityRow a{};
    a.run = r.name, a.kind = to_string(k);
    a.g = std::hypot(r.gx, r.gz);
    a.theta_deg = std::atan2(r.gx, -r.gz) * 180.0 / std::numbers::pi;
    a.mu = seg->mu, a.ratio = r.ratio;
    a.F_seg = res.uses[i].F_seg, a.F_seg_err = res.uses[i].F_seg_err;
    const double dPdz = seg->dPdz, dtdz = seg->dtaudz;
    const double sP = std::isfinite(seg->dPdz_err) ? seg->dPdz_err : 0.0;
    const double sT = std::isfinite(seg->dtaudz_err) ? seg->dtaudz_err : 0.0;
    const double dc = r.ratio * r.d, A = std::numbers::pi * dc * dc / 4;
    a.status = "ok";
    // The term the gravity does not drive (G for vertical, F for horizontal gravity) multiplies a
    // gradient that vanishes up to noise: without a table for it, it is taken as 0 and said so.
    auto look = [&](const std::optional<laws::Table>& t, const char* nm, bool driven, double& v, double& e) {
      v = 0, e = 0;
      if (!t || !t->covers_ratio(r.ratio)) {
        const std::string why = std::string(nm) + (t ? " not calibrated at R = " + num(r.ratio) : " absent");
        if (driven) {
          a.status = why;
          v = e = NAN;
        } else {
          a.status = why + ": its term set to 0";
        }
        return;
      }
      if (a.mu < t->x_min() || a.mu > t->x_max()) a.status = std::string(nm) + " clamped to its mu range";
      v = (*t)(a.mu, r.ratio, laws::OutOfRange::clamp);
      e = t->stderr_at(a.mu, r.ratio, laws::OutOfRange::clamp);
    };
    double F = 0, Fe = 0, G = 0, Ge = 0;
    look(L.F, "F", k != GravityKind::horizontal, F, Fe);
    const std::string st1 = a.status;
    look(L.G, "G", k != GravityKind::vertical, G, Ge);
    if (st1 != "ok" && a.status == "ok") a.status = st1;
    const laws::SegregationForce f = laws::segregation_force(F, G, dc, dPdz, dtdz);
    a.F_th = f.total, a.pressure_term = f.pressure_term, a.shear_term = f.shear_term;
    a.F_th_err = A * std::sqrt(std::pow(Fe * dPdz, 2) + std::pow(F * sP, 2) + std::pow(Ge * dtdz, 2) +
                               std::pow(G * sT, 2));
    res.additivity.push_back(a);
  }
  return res;
}

fs::path sibling_path(const fs::path& laws_file, const std::string& suffix) {
  fs::path p = laws_file;
  p.replace_filename(laws_file.stem().string() + "." + suffix);
  return p;
}

namespace {
// A number of one kind's summary, NaN for a run of another kind.
template <class S>
double field(const S* s, double S::*m) {
  return s ? s->*m : NAN;
}

std::string csv(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}
std::string quote(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}
}  // namespace

void write_outputs(const fs::path& laws_file, const CalibrationResult& res, const std::vector<RunRecord>& runs) {
  if (laws_file.has_parent_path()) fs::create_directories(laws_file.parent_path());
  laws::write_law_file(laws_file.string(), res.laws);
  {
    std::ostringstream os;
    os << "run,sweep,experiment,gravity,gx,gz,ratio,P0,V,I,I_err,mu,mu_err,mu_bulk,mu_bulk_err,phi,phi_err,F_seg,F_seg_err,dPdz,"
          "dPdz_err,dtaudz,dtaudz_err,weight,grad_used,grad_used_err,scaled,scaled_err,C_d,C_d_err,a,a_err,wall_s,particles,steady,role,status,dir\n";
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const RunRecord& r = runs[i];
      const RunUse& u = res.uses[i];
      const dem::FlowSummary& f = r.flow();
      const auto* seg = r.as<dem::SegregationSummary>();
      const auto* drag = r.as<dem::DragSummary>();
      const auto* diff = r.as<dem::DiffusionSummary>();
      os << quote(r.name) << ',' << quote(r.sweep) << ',' << r.experiment() << ','
         << (u.role == "F" ? "vertical" : u.role == "G" ? "horizontal" : to_string(classify_gravity(r.gx, r.gz, 1e-9))) << ',' << csv(r.gx) << ',' << csv(r.gz) << ','
         << csv(r.ratio) << ',' << csv(r.P0) << ',' << csv(r.V);
      for (double v : {f.I, f.I_err, f.mu, f.mu_err, f.mu_bulk, f.mu_bulk_err, f.phi, f.phi_err}) os << ',' << csv(v);
      os << ',' << csv(u.F_seg) << ',' << csv(u.F_seg_err);
      for (auto m : {&dem::SegregationSummary::dPdz, &dem::SegregationSummary::dPdz_err, &dem::SegregationSummary::dtaudz,
                     &dem::SegregationSummary::dtaudz_err, &dem::SegregationSummary::weight})
        os << ',' << csv(field(seg, m));
      os << ',' << csv(u.grad) << ',' << csv(u.grad_err) << ',' << csv(u.scaled) << ',' << csv(u.scaled_err);
      os << ',' << csv(field(drag, &dem::DragSummary::C_d)) << ',' << csv(field(drag, &dem::DragSummary::C_d_err))
         << ',' << csv(field(diff, &dem::DiffusionSummary::a)) << ',' << csv(field(diff, &dem::DiffusionSummary::a_err))
         << ',' << csv(f.wall_s) << ',' << csv(static_cast<double>(f.particles));
      // 1 | 0 | -1: the DEM's steadiness flag, -1 when the summary has none
      os << ',' << (f.steady ? (*f.steady ? 1 : 0) : -1) << ',' << u.role << ',' << quote(u.status) << ','
         << quote(r.dir.string()) << '\n';
    }
    common::write_text_atomic(sibling_path(laws_file, "runs.csv"), os.str());
  }
  {
    std::ostringstream os;
    os << "run,kind,theta_deg,g,mu,ratio,F_seg,F_seg_err,F_seg_th,F_seg_th_err,pressure_term,shear_term,status\n";
    for (const auto& a : res.additivity)
      os << quote(a.run) << ',' << a.kind << ',' << csv(a.theta_deg) << ',' << csv(a.g) << ',' << csv(a.mu) << ','
         << csv(a.ratio) << ',' << csv(a.F_seg) << ',' << csv(a.F_seg_err) << ',' << csv(a.F_th) << ','
         << csv(a.F_th_err) << ',' << csv(a.pressure_term) << ',' << csv(a.shear_term) << ',' << quote(a.status)
         << '\n';
    common::write_text_atomic(sibling_path(laws_file, "additivity.csv"), os.str());
  }
  {
    toml::table t;
    t.insert("laws", laws_file.filename().string());
    t.insert("provisional", res.laws.provisional);
    t.insert("provisional_parts", res.laws.provisional_parts);
    t.insert("provenance", toml::table{{"source", res.laws.provenance.source},
                                       {"command", res.laws.provenance.command},
                                       {"version", res.laws.provenance.version},
                                       {"date", res.laws.provenance.date}});
    const laws::Rheology& R = res.laws.rheology;
    toml::table rh{{"form", laws::to_string(R.form)}, {"calibrated", res.rheology.has_value()},
                   {"mu_column", res.rheology_mu_column},
                   {"mu_c", R.mu_c}, {"mu_c_err", R.mu_c_err}, {"phi_c", R.phi_c}, {"phi_c_err", R.phi_c_err},
                   {"a_phi", R.a_phi}, {"a_phi_err", R.a_phi_err}};
    if (R.form == laws::RheologyForm::linear)
      rh.insert("b", R.b), rh.insert("b_err", R.b_err);
    else
      rh.insert("mu_2", R.mu_2), rh.insert("mu_2_err", R.mu_2_err), rh.insert("I_0", R.I_0),
          rh.insert("I_0_err", R.I_0_err);
    if (res.rheology) {
      rh.insert("runs", res.rheology->points);
      rh.insert("mu_chi2", res.rheology->mu_chi2), rh.insert("mu_dof", res.rheology->mu_dof);
      rh.insert("phi_chi2", res.rheology->phi_line.chi2), rh.insert("phi_dof", res.rheology->phi_line.dof);
    }
    t.insert("rheology", rh);
    toml::table tp;
    for (const auto& [k, v] : res.table_points) tp.insert(k, v);
    t.insert("table_runs", tp);
    toml::array notes;
    for (const auto& n : res.notes) notes.push_back(n);
    t.insert("notes", notes);
    std::ostringstream os;
    os << "# segflux calibrate: fit report (" << common::utc_now_iso8601() << ")\n" << t << "\n";
    common::write_text_atomic(sibling_path(laws_file, "fit.toml"), os.str());
  }
}

}  // namespace segflux::calibrate
