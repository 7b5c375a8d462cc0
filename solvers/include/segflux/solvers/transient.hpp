#pragma once
// Time integration of the semi-discrete (linear, tridiagonal) system dc/dt = A c.
// Back ends, chosen by name at the edge (CLI / bench):
//   "implicit"    own scheme: TR-BDF2 or backward Euler on a tridiagonal (Thomas) solve
//   "cvode"       SUNDIALS CVODE, BDF, Newton with a tridiagonal (Thomas) SUNLinearSolver
//   "arkode-imex" SUNDIALS ARKODE ARKStep, advection explicit, diffusion implicit
//   "dopri5"      Boost.Odeint runge_kutta_dopri5, adaptive
//   "rosenbrock4" Boost.Odeint rosenbrock4, adaptive, with the Jacobian
//   "expm"        exp(tA)c0 exactly in time: contour integral of the resolvent,
//                 one complex tridiagonal solve per quadrature node (expm.cpp)
// Every back end returns the solution with its counters and wall time; library
// failures become SolverError naming the back end and the flag.
//
// What the returned c guarantees, for every back end: no NaN (a non-finite
// value is a SolverError), c ≥ 0 (clip_negative, default on), and the mass of
// each connected region (between plug faces) equal to that of c0 to round-off
// (a final rescaling; raw_mass_drift reports the drift before it). As
// integrated, none of the six schemes is positivity preserving in general;
// the negatives seen stay below 10·(atol + rtol·max c) (tests/solvers).
// Explicit parts (dopri5, the advection of arkode-imex) refuse a run whose
// stable step would need more than max_steps steps or max_wall_s (estimated
// up front, then extrapolated from the first 0.25 s), naming Δt ≤ Δz²/(2D)
// and the advective CFL Δt ≤ Δz/|w|.
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "segflux/solvers/problem.hpp"

namespace segflux::solvers {

struct SolverError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct TransientOptions {
  double t_end = 1.0;        ///< [s]
  double rtol = 1e-6;
  double atol = 1e-12;       ///< absolute tolerance in units of c
  double max_wall_s = 600;   ///< refuse to run longer (SolverError)
  long max_steps = 50'000'000;
  /// Called now and then with (t, t_end); the CLI draws progress from it.
  /// At most every 0.1 s of wall time, and once at t_end.
  std::function<void(double, double)> progress;
  /// Initial step [s]; 0 lets each back end choose.
  double h0 = 0.0;
  /// Negative values of the order of the local error tolerance can appear
  /// with every back end except backward Euler (none of the higher-order
  /// schemes is positivity preserving). When true, the returned c has them set
  /// to 0 and the positive cells rescaled so the mass is unchanged;
  /// TransientResult::raw_min_c and clipped_mass say how much was removed.
  bool clip_negative = true;
  /// CVODE only: CVodeSetConstraints(c ≥ 0), so that CVODE itself keeps the
  /// iterates non-negative (it cuts the step when a component would go
  /// negative). Off by default: clip_negative gives c ≥ 0 at lower cost.
  bool cvode_constraints = false;
  /// CVODE only: SUNLinSol_Band on a band matrix instead of the tridiagonal
  /// SUNLinearSolver (same answer to round-off; slower; kept as the reference
  /// the tests compare the tridiagonal solver with).
  bool cvode_band = false;
  /// rosenbrock4 works on odeint's dense ublas matrices (O(N²) memory,
  /// O(N³) per step); it refuses above this many cells.
  std::size_t rosenbrock4_max_cells = 600;
};

/// What each back end counts (0 where it does not apply):
struct Counters {
  long steps = 0;         ///< accepted steps (expm: accepted substeps)
  long rhs_evals = 0;     ///< evaluations of A·c
  long jac_evals = 0;     ///< Jacobian evaluations (A is built once: 1 where the back end reuses it)
  long linear_solves = 0; ///< linear systems solved (expm: complex tridiagonal solves, one per node per substep)
  long nonlinear_iterations = 0;  ///< Newton iterations (cvode, arkode-imex)
  long factorizations = 0;        ///< matrix factorizations (cvode: of I − γA; implicit: of I − d h A)
  long failed_steps = 0;  ///< rejected steps (error test failures)
};

struct TransientResult {
  std::vector<double> c;
  Counters counters;
  double wall_s = 0.0;
  double mass_drift = 0.0;  ///< |m(t_end) − m(0)| / m(0) of the returned c
  /// The same as integrated, before the final projection: round-off in the
  /// linear solves grows like eps·(D/Δz²)·Δt, so it reaches 1e-8 on fine grids
  /// or huge steps; integrate() then rescales each connected region (cut by
  /// plug faces) back to its initial mass, a change of that relative size.
  double raw_mass_drift = 0.0;
  double min_c = 0.0;
  double raw_min_c = 0.0;     ///< min c as integrated, before clip_negative
  double clipped_mass = 0.0;  ///< mass of the negative values removed / m(0)
  double t_reached = 0.0;     ///< = t_end on success
  std::string method;
};

/// The names above, in that order.
const std::vector<std::string>& transient_methods();

/// Integrate from c0 to t_end. Throws std::invalid_argument for an unknown
/// method (listing the known ones) and SolverError for a failure. An explicit
/// method refuses (SolverError naming the stability limit Δt ≤ Δz²/(2D) and
/// suggesting an implicit method) when the steps it would need exceed max_steps.
TransientResult integrate(const Problem& p, const std::vector<double>& c0,
                          const std::string& method, const TransientOptions& opt);

/// c at each of `times` (strictly increasing, > 0; opt.t_end is ignored): one
/// integrate() from each output to the next, so result k holds c(times[k]),
/// the counters and wall time of the interval (times[k−1], times[k]], and every
/// guarantee of integrate(); errors add up over the intervals. For "expm" each
/// interval costs one contour sum when its estimate passes (no stepping
/// between outputs), the cheap way to sample a transient at many times.
/// Throws std::invalid_argument for unordered or non-positive times.
std::vector<TransientResult> integrate_at(const Problem& p, const std::vector<double>& c0,
                                          const std::string& method, const std::vector<double>& times,
                                          const TransientOptions& opt);

}  // namespace segflux::solvers
