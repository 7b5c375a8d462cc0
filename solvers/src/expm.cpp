// "expm": c(t) = exp(tA) c0, exact in time, by a contour integral of the resolvent.
//
//   exp(τA) c = (1/2πi) ∫_Γ e^ζ (ζ − τA)^{-1} c dζ,
//
// on the parabola ζ(u) = M (1 + iu)², u ∈ ℝ, with the trapezoidal rule in u: the
// optimal parabolic contour of Weideman & Trefethen, Math. Comp. 76 (2007) 1341
// (§3): for an N-point rule, M = πN/24 and step h = 6/N on |u| ≤ 3, error
// ≈ 2·e^{−1.047 N} for every λ ≤ 0 (measured here: N = 14 gives 9.0e-7, N = 20
// 1.7e-9 on λ ∈ [−1e8, 0]). The spectrum of A is real and ≤ 0 (A is similar to a
// symmetric negative semi-definite matrix: detailed balance of the SG flux), so
// Γ encloses it. Real A and c make the nodes u and −u conjugate: only u ≥ 0 is
// solved, each node one complex tridiagonal solve, O(N).
//
// Error estimate: two nested rules on the same parabola. The coarse one is the
// N-point rule above; the fine one halves the step and runs to
// |u| ≤ √(9 + 52.7/N), where e^{Re ζ} = 1e-3·e^{−1.047N} (its truncation is then
// 1e-3 of the coarse error, its discretisation error ≈ 0.45·(coarse error)²;
// measured on λ ≤ 0: fine ≈ 1e-5·coarse), and shares every coarse node. The
// fine sum is returned; |fine − coarse| plus the
// rounding of the sum (8 ε Σ|terms|) estimates the coarse error, and a substep
// is accepted when its weighted RMS norm (weights 1/(atol + rtol|c|), as for the
// other back ends) is ≤ 1, so the returned result is far more accurate than
// rtol (the coarse rule alone meets it). Both rules are normalised to give
// exactly 1 at λ = 0, so the steady state is a fixed point to round-off.
//
// Non-normality: at high Péclet number A is far from normal (the similarity
// to the symmetric matrix has condition number ~ √(c_eq max / c_eq min)), and
// the rule is accurate only where the rational approximation is good on the
// pseudospectra of τA (roughly the ellipses of the local symbol; docs/numerics.md
// gives the bound on τ they imply, far too pessimistic to use). So the whole
// interval is tried first; a substep whose estimate fails is halved (the rest
// of the interval cut into twice as many equal substeps), and after a
// comfortably accurate substep (estimate < 0.05) their length is doubled again.
// Measured against exp(tA)c in long double at total Péclet 1 … 1e4 with plug and
// pure-advection faces (tests/solvers/test_expm.cpp): error ≤ 1.3e-12 at
// rtol = 1e-6. Refused with a SolverError (no fallback): a tolerance below the
// rounding of the sum, or more than max_steps substeps (or 40 halvings).
//
// Pivots: for Im z > 0 every pivot of z − A has Im ≥ Im z (they are those of
// the complex-symmetric z − B), and z = M/τ > 0 at u = 0 gives an M-matrix, so
// the Thomas algorithm needs no pivoting.
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>

#include "backend.hpp"

namespace segflux::solvers::detail {

namespace {

using cplx = std::complex<double>;

/// The nested rules: nodes ζ_j = M(1 + i u_j)², u_j = j h/2, j = 0..J; weights
/// of the fine rule (all j) and the coarse one (even j with u_j ≤ 3), already
/// doubled for the conjugate half and normalised to 1 at λ = 0.
struct Rules {
  double M = 0;
  std::vector<cplx> zeta, wf, wc;
};

Rules make_rules(int n_coarse) {
  Rules r;
  const double n = n_coarse;
  r.M = M_PI * n / 24.0;
  const double h = 6.0 / n, hf = 0.5 * h;
  // J + 1 nodes, rounded up to whole blocks of the solver (8): the extra nodes
  // only extend the fine rule's truncation, at no extra cost.
  const int J = 8 * ((static_cast<int>(std::floor(std::sqrt(9.0 + 52.7 / n) / hf)) + 8) / 8) - 1;
  const int Jc = static_cast<int>(std::floor(3.0 / hf + 1e-9));
  cplx sf = 0, sc = 0;
  for (int j = 0; j <= J; ++j) {
    const double u = j * hf;
    const cplx q(1.0, u);
    const cplx z = r.M * q * q;
    const cplx g = std::exp(z) * q * (r.M / M_PI) * (j == 0 ? 1.0 : 2.0);
    r.zeta.push_back(z);
    r.wf.push_back(g * hf);
    r.wc.push_back((j % 2 == 0 && j <= Jc) ? g * h : cplx(0.0));
    sf += r.wf.back() / z;
    sc += r.wc.back() / z;
  }
  for (auto& w : r.wf) w /= sf.real();
  for (auto& w : r.wc) w /= sc.real();
  return r;
}

/// Coarse rule size for a tolerance: 2.1 e^{−1.047N} ≤ tol/2.
int coarse_points(double rtol) {
  const int n = static_cast<int>(std::ceil(std::log(4.2 / rtol) / 1.047));
  return std::clamp(n, 8, 34);
}

/// The rule for one substep τ: nodes z_j = ζ_j/τ, solves of (z_j − A)x = c.
/// Nodes go in blocks of kBlock through a fused Thomas sweep (forward
/// elimination with the right-hand side, then back substitution accumulating
/// the sums), so the working set (4 doubles per cell and node of a block) stays
/// in cache at N = 2000, and the inner loops over the block vectorise.
class ResolventSet {
 public:
  static constexpr std::size_t kBlock = 8;
  ResolventSet(const Tridiag& a, const Rules& r)
      : a_(a), r_(r), n_(a.size()), k_(r.zeta.size()), nb_((k_ + kBlock - 1) / kBlock) {
    const std::size_t m = nb_ * kBlock;
    zr_.assign(m, 1.0);  // padding nodes: z = 1 (harmless), weight 0
    zi_.assign(m, 0.0);
    wfr_.assign(m, 0.0);
    wfi_.assign(m, 0.0);
    wcr_.assign(m, 0.0);
    wci_.assign(m, 0.0);
    wfa_.assign(m, 0.0);
    cpr_.resize(n_ * kBlock);
    cpi_.resize(n_ * kBlock);
    yr_.resize(n_ * kBlock);
    yi_.resize(n_ * kBlock);
  }
  void set_tau(double tau) {
    tau_ = tau;
    for (std::size_t j = 0; j < k_; ++j) {
      zr_[j] = r_.zeta[j].real() / tau;
      zi_[j] = r_.zeta[j].imag() / tau;
      wfr_[j] = r_.wf[j].real() / tau;
      wfi_[j] = r_.wf[j].imag() / tau;
      wcr_[j] = r_.wc[j].real() / tau;
      wci_[j] = r_.wc[j].imag() / tau;
      wfa_[j] = std::abs(r_.wf[j]) / tau;
    }
  }
  double tau() const { return tau_; }
  std::size_t nodes() const { return k_; }
  /// fine = Re Σ wf_j x_j, coarse = Re Σ wc_j x_j, mag = Σ |wf_j||x_j|, x_j = (z_j − A)^{-1} c / τ.
  void apply(const double* c, double* fine, double* coarse, double* mag) {
    std::fill(fine, fine + n_, 0.0);
    std::fill(coarse, coarse + n_, 0.0);
    std::fill(mag, mag + n_, 0.0);
    constexpr std::size_t B = kBlock;
    for (std::size_t b = 0; b < nb_; ++b) {
      const double* zr = &zr_[b * B];
      const double* zi = &zi_[b * B];
      // Forward: den = z − di + lo·cp_{i−1}, cp_i = −up/den, y_i = (c_i + lo·y_{i−1})/den.
      for (std::size_t i = 0; i < n_; ++i) {
        const double di = a_.di[i], lo = (i > 0) ? a_.lo[i] : 0.0, up = (i + 1 < n_) ? a_.up[i] : 0.0;
        const std::size_t q = (i > 0) ? i - 1 : 0;
        const double* pr = &cpr_[q * B];
        const double* pi = &cpi_[q * B];
        const double* qr = &yr_[q * B];
        const double* qi = &yi_[q * B];
        double* cr = &cpr_[i * B];
        double* ci = &cpi_[i * B];
        double* yr = &yr_[i * B];
        double* yi = &yi_[i * B];
        const double ri = c[i];
        for (std::size_t j = 0; j < B; ++j) {
          const double dr = zr[j] - di + lo * pr[j], dm = zi[j] + lo * pi[j];
          const double s = 1.0 / (dr * dr + dm * dm);
          const double vr = dr * s, vi = -dm * s;
          const double br = ri + lo * qr[j], bi = lo * qi[j];
          cr[j] = -up * vr;
          ci[j] = -up * vi;
          yr[j] = br * vr - bi * vi;
          yi[j] = br * vi + bi * vr;
        }
      }
      const double* wfr = &wfr_[b * B];
      const double* wfi = &wfi_[b * B];
      const double* wcr = &wcr_[b * B];
      const double* wci = &wci_[b * B];
      const double* wfa = &wfa_[b * B];
      // Back substitution x_i = y_i − cp_i x_{i+1}, and the weighted sums.
      for (std::size_t i = n_; i-- > 0;) {
        double* yr = &yr_[i * B];
        double* yi = &yi_[i * B];
        if (i + 1 < n_) {
          const double* cr = &cpr_[i * B];
          const double* ci = &cpi_[i * B];
          const double* xr = &yr_[(i + 1) * B];
          const double* xi = &yi_[(i + 1) * B];
          for (std::size_t j = 0; j < B; ++j) {
            const double ur = yr[j] - (cr[j] * xr[j] - ci[j] * xi[j]);
            const double ui = yi[j] - (cr[j] * xi[j] + ci[j] * xr[j]);
            yr[j] = ur;
            yi[j] = ui;
          }
        }
        double f = 0, g = 0, m = 0;
        for (std::size_t j = 0; j < B; ++j) {
          f += wfr[j] * yr[j] - wfi[j] * yi[j];
          g += wcr[j] * yr[j] - wci[j] * yi[j];
          m += wfa[j] * (std::fabs(yr[j]) + std::fabs(yi[j]));  // ≥ |w||x|, ≤ √2 |w||x|
        }
        fine[i] += f;
        coarse[i] += g;
        mag[i] += m;
      }
    }
  }

 private:
  const Tridiag& a_;
  const Rules& r_;
  std::size_t n_, k_, nb_;
  double tau_ = 0;
  std::vector<double> zr_, zi_, wfr_, wfi_, wcr_, wci_, wfa_;
  std::vector<double> cpr_, cpi_, yr_, yi_;
};

}  // namespace

void run_expm(const Problem&, const Tridiag& a, std::vector<double>& c, const TransientOptions& opt,
              Counters& k, Monitor& mon) {
  const std::size_t n = c.size();
  // The rule's error is relative to max|c| in every component; where c << max c only
  // atol bounds it, so the coarse rule is sized for min(rtol, atol/max c).
  const double cmax = *std::max_element(c.begin(), c.end());
  const Rules rules = make_rules(coarse_points(cmax > 0 ? std::min(opt.rtol, opt.atol / cmax) : opt.rtol));
  auto too_many = [&](double m, const std::string& why) {
    std::ostringstream os;
    os.precision(3);
    os << "expm: refusing: " << why << " needs " << m << " substeps > max_steps = " << opt.max_steps
       << " to reach t_end = " << opt.t_end << " s; use method \"cvode\" or \"implicit\"";
    throw SolverError(os.str());
  };
  ResolventSet rs(a, rules);
  std::vector<double> fine(n), coarse(n), mag(n);
  const double eps = std::numeric_limits<double>::epsilon();
  long left = 1;  // substeps still to take, each of length rs.tau()
  rs.set_tau(opt.t_end);
  k.jac_evals = 1;
  int halvings = 0;
  double t = 0.0;
  while (left > 0) {
    mon.tick(t);
    rs.apply(c.data(), fine.data(), coarse.data(), mag.data());
    k.linear_solves += static_cast<long>(rs.nodes());
    double s = 0, s_round = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double wgt = opt.atol + opt.rtol * std::max(std::fabs(fine[i]), std::fabs(c[i]));
      const double ro = 8 * eps * mag[i] / wgt;
      const double q = std::fabs(fine[i] - coarse[i]) / wgt + ro;
      s += q * q;
      s_round += ro * ro;
    }
    const double err = std::sqrt(s / static_cast<double>(n));
    const double err_round = std::sqrt(s_round / static_cast<double>(n));
    if (err <= 1.0 && std::isfinite(err)) {
      // A cell cut off by plug faces on both sides does not move (the rule
      // would return it to a few ulps).
      for (std::size_t i = 0; i < n; ++i)
        if (a.di[i] == 0 && a.lo[i] == 0 && a.up[i] == 0) fine[i] = c[i];
      c.swap(fine);
      ++k.steps;
      t = (--left == 0) ? opt.t_end : t + rs.tau();
      // Comfortably accurate: try substeps twice as long (the estimate guards them).
      if (err < 0.05 && left >= 2 && left % 2 == 0) {
        left /= 2;
        rs.set_tau((opt.t_end - t) / static_cast<double>(left));
      }
      continue;
    }
    ++k.failed_steps;
    if (err_round > 0.5 || !std::isfinite(err)) {
      std::ostringstream os;
      os.precision(3);
      os << "expm: refusing: the rounding error of the contour sum (" << err_round
         << " of the tolerance) exceeds rtol = " << opt.rtol << ", atol = " << opt.atol << " at t = " << t
         << "; loosen the tolerances or use method \"cvode\"";
      throw SolverError(os.str());
    }
    // Halve the remaining substeps.
    left *= 2;
    if (++halvings > 40 || static_cast<double>(k.steps + left) > static_cast<double>(opt.max_steps))
      too_many(static_cast<double>(k.steps + left),
               "the error estimate of the contour rule (" + std::to_string(err) +
                   " of the tolerance, at high Peclet number)");
    rs.set_tau((opt.t_end - t) / static_cast<double>(left));
  }
}

}  // namespace segflux::solvers::detail
