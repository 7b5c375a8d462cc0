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
// N-point rule above; the fine one halves the step and runs to |u| ≤ √17 (where
// e^{Re ζ} = e^{−16M} = e^{−2.09N}), error ≈ 0.45·(coarse error)² on λ ≤ 0, and
// shares every coarse node. The fine sum is returned; |fine − coarse| plus the
// rounding of the sum (8 ε Σ|terms|) estimates the coarse error, and a substep
// is accepted when its weighted RMS norm (weights 1/(atol + rtol|c|), as for the
// other back ends) is ≤ 1, so the returned result is far more accurate than
// rtol (the coarse rule alone meets it). Both rules are normalised to give
// exactly 1 at λ = 0, so the steady state is a fixed point to round-off.
//
// Non-normality: at high Péclet number A is far from normal (the similarity
// to the symmetric matrix has condition number ~ √(c_eq max / c_eq min)) and
// exp(τA)c is approximated well only if the rational approximation is good on
// the pseudospectra of τA, roughly the union over faces of the ellipses of the
// local symbol, X = −α(1 − cos θ), Y = β sin θ with α = τ(a + b)/Δ, β = τ|w|/Δ
// (Reichel & Trefethen, Linear Algebra Appl. 162 (1992) 153). The ellipse lies
// inside the parabola X = M′ − Y²/(4M′) iff τ ≤ 2M′(α/τ + β/τ)/(β/τ)², i.e.
// τ ≤ 2M′Δ(a + b)/w² (→ 4M′D/w² at small cell Péclet, a CFL-like 4M′Δ/|w| at
// large): t_end is cut into equal substeps that short (M′ = M/2), and a
// substep whose estimate fails is halved. A run that would need more than
// max_steps substeps, or whose rounding alone exceeds the tolerance, is
// refused with a SolverError saying which.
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
  const int J = static_cast<int>(std::floor(std::sqrt(17.0) / hf));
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

/// All nodes of the rule factored for one substep τ: z_j = ζ_j/τ, z_j − A.
class ResolventSet {
 public:
  ResolventSet(const Tridiag& a, const Rules& r) : a_(a), r_(r), n_(a.size()), k_(r.zeta.size()) {
    cpr_.resize(n_ * k_);
    cpi_.resize(n_ * k_);
    ivr_.resize(n_ * k_);
    ivi_.resize(n_ * k_);
    yr_.resize(n_ * k_);
    yi_.resize(n_ * k_);
    zr_.resize(k_);
    zi_.resize(k_);
  }
  void factor(double tau) {
    tau_ = tau;
    for (std::size_t j = 0; j < k_; ++j) {
      zr_[j] = r_.zeta[j].real() / tau;
      zi_[j] = r_.zeta[j].imag() / tau;
    }
    wfr_.resize(k_);
    wfi_.resize(k_);
    wcr_.resize(k_);
    wci_.resize(k_);
    wfa_.resize(k_);
    for (std::size_t j = 0; j < k_; ++j) {
      wfr_[j] = r_.wf[j].real() / tau_;
      wfi_[j] = r_.wf[j].imag() / tau_;
      wcr_[j] = r_.wc[j].real() / tau_;
      wci_[j] = r_.wc[j].imag() / tau_;
      wfa_[j] = std::abs(r_.wf[j]) / tau_;
    }
    for (std::size_t i = 0; i < n_; ++i) {
      const double di = a_.di[i], lo = a_.lo[i], up = (i + 1 < n_) ? a_.up[i] : 0.0;
      double* cr = &cpr_[i * k_];
      double* ci = &cpi_[i * k_];
      double* vr = &ivr_[i * k_];
      double* vi = &ivi_[i * k_];
      const double* pr = (i > 0) ? &cpr_[(i - 1) * k_] : nullptr;
      const double* pi = (i > 0) ? &cpi_[(i - 1) * k_] : nullptr;
      for (std::size_t j = 0; j < k_; ++j) {
        // den = z − di + lo·cp_{i−1}; inv = 1/den; cp = −up·inv
        double dr = zr_[j] - di, dim = zi_[j];
        if (pr) {
          dr += lo * pr[j];
          dim += lo * pi[j];
        }
        const double s = 1.0 / (dr * dr + dim * dim);
        vr[j] = dr * s;
        vi[j] = -dim * s;
        cr[j] = -up * vr[j];
        ci[j] = -up * vi[j];
      }
    }
  }
  double tau() const { return tau_; }
  std::size_t nodes() const { return k_; }
  /// fine = Re Σ wf_j x_j, coarse = Re Σ wc_j x_j, mag = Σ |wf_j||x_j|, x_j = (z_j − A)^{-1} c / τ.
  void apply(const double* c, double* fine, double* coarse, double* mag) {
    for (std::size_t i = 0; i < n_; ++i) {
      const double lo = a_.lo[i];
      const double* vr = &ivr_[i * k_];
      const double* vi = &ivi_[i * k_];
      double* yr = &yr_[i * k_];
      double* yi = &yi_[i * k_];
      const double* qr = (i > 0) ? &yr_[(i - 1) * k_] : nullptr;
      const double* qi = (i > 0) ? &yi_[(i - 1) * k_] : nullptr;
      for (std::size_t j = 0; j < k_; ++j) {
        // y = (c_i + lo·y_{i−1})·inv
        double br = c[i], bi = 0.0;
        if (qr) {
          br += lo * qr[j];
          bi += lo * qi[j];
        }
        yr[j] = br * vr[j] - bi * vi[j];
        yi[j] = br * vi[j] + bi * vr[j];
      }
    }
    for (std::size_t i = n_; i-- > 0;) {
      double* yr = &yr_[i * k_];
      double* yi = &yi_[i * k_];
      if (i + 1 < n_) {
        const double* cr = &cpr_[i * k_];
        const double* ci = &cpi_[i * k_];
        const double* xr = &yr_[(i + 1) * k_];
        const double* xi = &yi_[(i + 1) * k_];
        for (std::size_t j = 0; j < k_; ++j) {
          yr[j] -= cr[j] * xr[j] - ci[j] * xi[j];
          yi[j] -= cr[j] * xi[j] + ci[j] * xr[j];
        }
      }
      // Four partial sums per quantity: independent chains the compiler can pipeline.
      double f[4] = {0, 0, 0, 0}, g[4] = {0, 0, 0, 0}, m[4] = {0, 0, 0, 0};
      for (std::size_t j = 0; j < k_; ++j) {
        const std::size_t l = j & 3;
        f[l] += wfr_[j] * yr[j] - wfi_[j] * yi[j];
        g[l] += wcr_[j] * yr[j] - wci_[j] * yi[j];
        m[l] += wfa_[j] * (std::fabs(yr[j]) + std::fabs(yi[j]));  // ≥ |w||x|, ≤ √2 |w||x|
      }
      fine[i] = (f[0] + f[1]) + (f[2] + f[3]);
      coarse[i] = (g[0] + g[1]) + (g[2] + g[3]);
      mag[i] = (m[0] + m[1]) + (m[2] + m[3]);
    }
  }

 private:
  const Tridiag& a_;
  const Rules& r_;
  std::size_t n_, k_;
  double tau_ = 0;
  std::vector<double> cpr_, cpi_, ivr_, ivi_, yr_, yi_, zr_, zi_;
  std::vector<double> wfr_, wfi_, wcr_, wci_, wfa_;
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
  rs.factor(opt.t_end);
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
      c.swap(fine);
      ++k.steps;
      t = (--left == 0) ? opt.t_end : t + rs.tau();
      // Comfortably accurate: try substeps twice as long (the estimate guards them).
      if (err < 0.05 && left >= 2 && left % 2 == 0) {
        left /= 2;
        rs.factor((opt.t_end - t) / static_cast<double>(left));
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
    rs.factor((opt.t_end - t) / static_cast<double>(left));
  }
}

}  // namespace segflux::solvers::detail
