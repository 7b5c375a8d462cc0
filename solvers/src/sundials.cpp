// "cvode" and "arkode-imex": SUNDIALS 6.4 back ends.
//
// cvode: CVODE BDF (orders 1–5), Newton on the linear system (I − γA)x = b
//   solved by the Thomas algorithm (ShiftedSolver, operator.hpp) in a custom
//   SUNLinearSolver of type MATRIX_EMBEDDED: CVODE forms no matrix, and the
//   solver refactors whenever CVODE's current γ (CVodeGetCurrentGamma) differs
//   from the factored one, so every Newton solve is exact (one O(N) factor,
//   cheaper than any stale-γ correction). TransientOptions::cvode_band selects
//   SUNLinSol_Band on the analytic Jacobian A instead (the reference path the
//   tests compare with).
// arkode-imex: ARKStep additive Runge–Kutta (default ARK 4(3) tableau). The SG
//   flux is split exactly into an upwind-advection part (explicit) and the
//   remaining symmetric diffusion D·B(|Pe|) (implicit, linear, banded solve);
//   see operator.hpp. The explicit part is stable for dt ≲ dz/|w| (advective
//   CFL), which is passed to ARKStepSetStabilityFn.
// Every SUNDIALS object is owned by an RAII holder; every flag is checked and a
// failure becomes SolverError naming the function, the flag and SUNDIALS' message.
#include <arkode/arkode_arkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "backend.hpp"

namespace segflux::solvers::detail {

namespace {

struct Context {
  SUNContext ctx = nullptr;
  Context() {
    if (const int f = SUNContext_Create(nullptr, &ctx); f != 0 || !ctx)
      throw SolverError("SUNContext_Create failed with flag " + std::to_string(f));
  }
  ~Context() { SUNContext_Free(&ctx); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
};

struct NVecDel {
  void operator()(_generic_N_Vector* v) const { N_VDestroy(v); }
};
struct MatDel {
  void operator()(_generic_SUNMatrix* m) const { SUNMatDestroy(m); }
};
struct LSDel {
  void operator()(_generic_SUNLinearSolver* s) const { SUNLinSolFree(s); }
};
using NVec = std::unique_ptr<_generic_N_Vector, NVecDel>;
using Mat = std::unique_ptr<_generic_SUNMatrix, MatDel>;
using LinSol = std::unique_ptr<_generic_SUNLinearSolver, LSDel>;

template <class P>
P made(P p, const std::string& what) {
  if (!p) throw SolverError(what + " returned NULL (out of memory or bad arguments)");
  return p;
}

/// The last message SUNDIALS reported, so that it ends up in the exception.
void keep_message(int, const char* module, const char* function, char* msg, void* data) {
  auto* s = static_cast<std::string*>(data);
  *s = std::string(module ? module : "") + "::" + (function ? function : "") + ": " + (msg ? msg : "");
}

struct UserData {
  const Tridiag* whole = nullptr;     // cvode: A; arkode: the implicit (diffusion) part
  const Tridiag* explicit_ = nullptr;  // arkode: the explicit (advection) part
  double dt_cfl = 0;
};

int rhs_whole(realtype, N_Vector y, N_Vector yd, void* ud) {
  static_cast<UserData*>(ud)->whole->apply(N_VGetArrayPointer(y), N_VGetArrayPointer(yd));
  return 0;
}
int rhs_explicit(realtype, N_Vector y, N_Vector yd, void* ud) {
  static_cast<UserData*>(ud)->explicit_->apply(N_VGetArrayPointer(y), N_VGetArrayPointer(yd));
  return 0;
}
int jac_band(realtype, N_Vector, N_Vector, SUNMatrix J, void* ud, N_Vector, N_Vector, N_Vector) {
  const Tridiag& a = *static_cast<UserData*>(ud)->whole;
  const sunindextype n = static_cast<sunindextype>(a.size());
  SUNMatZero(J);
  for (sunindextype j = 0; j < n; ++j) {
    realtype* col = SUNBandMatrix_Column(J, j);
    if (j > 0) SM_COLUMN_ELEMENT_B(col, j - 1, j) = a.up[j - 1];
    SM_COLUMN_ELEMENT_B(col, j, j) = a.di[j];
    if (j + 1 < n) SM_COLUMN_ELEMENT_B(col, j + 1, j) = a.lo[j + 1];
  }
  return 0;
}
int stab_cfl(N_Vector, realtype, realtype* hstab, void* ud) {
  *hstab = static_cast<UserData*>(ud)->dt_cfl;
  return 0;
}

// The tridiagonal SUNLinearSolver: content is a TridiagLS, ops gettype/setup/solve/free.
struct TridiagLS {
  ShiftedSolver solver;
  void* cvode_mem = nullptr;
  long solves = 0, factorizations = 0;
  std::vector<double> rhs;
  explicit TridiagLS(const Tridiag& a) : solver(a), rhs(a.size()) {}
};
SUNLinearSolver_Type tri_gettype(SUNLinearSolver) { return SUNLINEARSOLVER_MATRIX_EMBEDDED; }
int tri_setup(SUNLinearSolver, SUNMatrix) { return SUNLS_SUCCESS; }  // γ is read at each solve
int tri_solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, realtype) {
  auto* t = static_cast<TridiagLS*>(S->content);
  realtype gamma = 0;
  if (CVodeGetCurrentGamma(t->cvode_mem, &gamma) != CV_SUCCESS) return SUNLS_PSET_FAIL_UNREC;
  if (gamma != t->solver.shift()) {
    t->solver.factor(gamma);
    ++t->factorizations;
  }
  const double* pb = N_VGetArrayPointer(b);
  std::copy(pb, pb + t->rhs.size(), t->rhs.begin());
  t->solver.solve(t->rhs.data(), N_VGetArrayPointer(x));
  ++t->solves;
  return SUNLS_SUCCESS;
}
int tri_free(SUNLinearSolver S) {
  if (!S) return SUNLS_SUCCESS;
  S->content = nullptr;  // owned by run_cvode
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

// Serial N_Vector operations compiled with the rest of segflux. Debian 12's
// SUNDIALS 6.4 libraries are built without optimisation (perf: the weighted
// norm loop of libsundials_cvode, with a stack spill per element, took 41 % of
// CVODE's time at N = 2000); CVODE's per-step work is a dozen of these O(N)
// loops, so they replace the library's in the vector's operation table (clones
// copy the table). Same arithmetic, same order of summation as nvector_serial.
namespace fastvec {
inline double* d(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype len(N_Vector v) { return NV_LENGTH_S(v); }
void linearsum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const double *px = d(x), *py = d(y);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = a * px[i] + b * py[i];
}
void constant(realtype c, N_Vector z) {
  double* pz = d(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) pz[i] = c;
}
void prod(N_Vector x, N_Vector y, N_Vector z) {
  const double *px = d(x), *py = d(y);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = px[i] * py[i];
}
void div(N_Vector x, N_Vector y, N_Vector z) {
  const double *px = d(x), *py = d(y);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = px[i] / py[i];
}
void scale(realtype c, N_Vector x, N_Vector z) {
  const double* px = d(x);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = c * px[i];
}
void abs(N_Vector x, N_Vector z) {
  const double* px = d(x);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = std::fabs(px[i]);
}
void inv(N_Vector x, N_Vector z) {
  const double* px = d(x);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = 1.0 / px[i];
}
void addconst(N_Vector x, realtype b, N_Vector z) {
  const double* px = d(x);
  double* pz = d(z);
  for (sunindextype i = 0, n = len(x); i < n; ++i) pz[i] = px[i] + b;
}
realtype wsqrsum(N_Vector x, N_Vector w) {
  const double *px = d(x), *pw = d(w);
  double s = 0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) {
    const double q = px[i] * pw[i];
    s += q * q;
  }
  return s;
}
realtype wrmsnorm(N_Vector x, N_Vector w) { return std::sqrt(wsqrsum(x, w) / static_cast<double>(len(x))); }
realtype maxnorm(N_Vector x) {
  const double* px = d(x);
  double m = 0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) m = std::max(m, std::fabs(px[i]));
  return m;
}
void install(N_Vector v) {
  v->ops->nvlinearsum = linearsum;
  v->ops->nvconst = constant;
  v->ops->nvprod = prod;
  v->ops->nvdiv = div;
  v->ops->nvscale = scale;
  v->ops->nvabs = abs;
  v->ops->nvinv = inv;
  v->ops->nvaddconst = addconst;
  v->ops->nvwrmsnorm = wrmsnorm;
  v->ops->nvwsqrsumlocal = wsqrsum;
  v->ops->nvmaxnorm = maxnorm;
  v->ops->nvmaxnormlocal = maxnorm;
}
}  // namespace fastvec

class Checker {
 public:
  Checker(std::string method, char* (*name)(long), const std::string& msg)
      : method_(std::move(method)), name_(name), msg_(msg) {}
  void operator()(int flag, const char* fn) const {
    if (flag >= 0) return;
    char* nm = name_(flag);
    const std::string s = nm ? nm : "?";
    std::free(nm);  // the *GetReturnFlagName functions return malloc'ed strings
    throw SolverError(method_ + ": " + fn + " failed with flag " + std::to_string(flag) + " (" + s +
                      ")" + (msg_.empty() ? "" : ": " + msg_));
  }

 private:
  std::string method_;
  char* (*name_)(long);
  const std::string& msg_;
};

void copy_in(N_Vector y, const std::vector<double>& c) {
  std::copy(c.begin(), c.end(), N_VGetArrayPointer(y));
}
void copy_out(N_Vector y, std::vector<double>& c) {
  const double* p = N_VGetArrayPointer(y);
  std::copy(p, p + c.size(), c.begin());
}

}  // namespace

void run_cvode(const Problem&, const Tridiag& a, std::vector<double>& c,
               const TransientOptions& opt, Counters& k, Monitor& mon) {
  const sunindextype n = static_cast<sunindextype>(c.size());
  Context sc;
  std::string msg;
  const Checker check("cvode", CVodeGetReturnFlagName, msg);
  NVec y(made(N_VNew_Serial(n, sc.ctx), "N_VNew_Serial"));
  fastvec::install(y.get());
  copy_in(y.get(), c);
  struct CvodeMem {
    void* p = nullptr;
    ~CvodeMem() { CVodeFree(&p); }
  } mem;
  mem.p = made(CVodeCreate(CV_BDF, sc.ctx), "CVodeCreate");
  check(CVodeSetErrHandlerFn(mem.p, keep_message, &msg), "CVodeSetErrHandlerFn");
  UserData ud;
  ud.whole = &a;
  check(CVodeInit(mem.p, rhs_whole, 0.0, y.get()), "CVodeInit");
  check(CVodeSetUserData(mem.p, &ud), "CVodeSetUserData");
  check(CVodeSStolerances(mem.p, opt.rtol, opt.atol), "CVodeSStolerances");
  Mat J;
  LinSol ls;
  TridiagLS tri(a);
  tri.cvode_mem = mem.p;
  if (opt.cvode_band) {
    J.reset(made(SUNBandMatrix(n, 1, 1, sc.ctx), "SUNBandMatrix"));
    ls.reset(made(SUNLinSol_Band(y.get(), J.get(), sc.ctx), "SUNLinSol_Band"));
    check(CVodeSetLinearSolver(mem.p, ls.get(), J.get()), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem.p, jac_band), "CVodeSetJacFn");
  } else {
    ls.reset(made(SUNLinSolNewEmpty(sc.ctx), "SUNLinSolNewEmpty"));
    ls->content = &tri;
    ls->ops->gettype = tri_gettype;
    ls->ops->setup = tri_setup;
    ls->ops->solve = tri_solve;
    ls->ops->free = tri_free;
    check(CVodeSetLinearSolver(mem.p, ls.get(), nullptr), "CVodeSetLinearSolver");
  }
  check(CVodeSetMaxNumSteps(mem.p, opt.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeSetStopTime(mem.p, opt.t_end), "CVodeSetStopTime");
  if (opt.h0 > 0) check(CVodeSetInitStep(mem.p, opt.h0), "CVodeSetInitStep");
  NVec cons;
  if (opt.cvode_constraints) {
    cons.reset(made(N_VNew_Serial(n, sc.ctx), "N_VNew_Serial"));
    N_VConst(1.0, cons.get());  // 1.0: component must be ≥ 0
    check(CVodeSetConstraints(mem.p, cons.get()), "CVodeSetConstraints");
  }
  realtype t = 0.0;
  long steps = 0;
  while (t < opt.t_end) {
    mon.tick(t);
    check(CVode(mem.p, opt.t_end, y.get(), &t, CV_ONE_STEP), "CVode");
    mon.check_steps(++steps, t);
  }
  copy_out(y.get(), c);
  long v = 0;
  check(CVodeGetNumSteps(mem.p, &v), "CVodeGetNumSteps");
  k.steps = v;
  check(CVodeGetNumRhsEvals(mem.p, &v), "CVodeGetNumRhsEvals");
  k.rhs_evals = v;
  check(CVodeGetNumNonlinSolvIters(mem.p, &v), "CVodeGetNumNonlinSolvIters");
  k.nonlinear_iterations = v;
  if (opt.cvode_band) {
    check(CVodeGetNumJacEvals(mem.p, &v), "CVodeGetNumJacEvals");
    k.jac_evals = v;
    check(CVodeGetNumLinSolvSetups(mem.p, &v), "CVodeGetNumLinSolvSetups");
    k.factorizations = v;
    k.linear_solves = k.nonlinear_iterations;  // a direct solver: one solve per Newton iteration
  } else {
    k.jac_evals = 1;  // A, built once
    k.factorizations = tri.factorizations;
    k.linear_solves = tri.solves;
  }
  check(CVodeGetNumErrTestFails(mem.p, &v), "CVodeGetNumErrTestFails");
  k.failed_steps = v;
}

void run_arkode_imex(const Problem& p, std::vector<double>& c, const TransientOptions& opt,
                     Counters& k, Monitor& mon) {
  const Tridiag adv = build_operator(p, Part::advection);
  const Tridiag dif = build_operator(p, Part::diffusion);
  const ExplicitLimits lim = explicit_limits(p, adv);
  // Upwind advection: the explicit ERK of ARK 4(3) is stable for Courant
  // numbers up to about 1 on it; refuse when that alone needs too many steps
  // (cost estimate: ~5 µs of ARKODE overhead per step plus ~50 ns per cell,
  // measured on the bench machine, 2026).
  refuse_if_hopeless("arkode-imex", p, lim, lim.dt_cfl, 5e-6 + 5e-8 * static_cast<double>(c.size()),
                     opt, mon);
  const sunindextype n = static_cast<sunindextype>(c.size());
  Context sc;
  std::string msg;
  const Checker check("arkode-imex", ARKStepGetReturnFlagName, msg);
  NVec y(made(N_VNew_Serial(n, sc.ctx), "N_VNew_Serial"));
  fastvec::install(y.get());
  copy_in(y.get(), c);
  UserData ud;
  ud.whole = &dif;
  ud.explicit_ = &adv;
  ud.dt_cfl = std::isfinite(lim.dt_cfl) ? lim.dt_cfl : 0.0;
  struct ArkMem {
    void* p = nullptr;
    ~ArkMem() { ARKStepFree(&p); }
  } mem;
  mem.p = made(ARKStepCreate(rhs_explicit, rhs_whole, 0.0, y.get(), sc.ctx), "ARKStepCreate");
  check(ARKStepSetErrHandlerFn(mem.p, keep_message, &msg), "ARKStepSetErrHandlerFn");
  check(ARKStepSetUserData(mem.p, &ud), "ARKStepSetUserData");
  check(ARKStepSStolerances(mem.p, opt.rtol, opt.atol), "ARKStepSStolerances");
  Mat J(made(SUNBandMatrix(n, 1, 1, sc.ctx), "SUNBandMatrix"));
  LinSol ls(made(SUNLinSol_Band(y.get(), J.get(), sc.ctx), "SUNLinSol_Band"));
  check(ARKStepSetLinearSolver(mem.p, ls.get(), J.get()), "ARKStepSetLinearSolver");
  check(ARKStepSetJacFn(mem.p, jac_band), "ARKStepSetJacFn");
  check(ARKStepSetLinear(mem.p, 0), "ARKStepSetLinear");  // f_i linear, Jacobian constant in t
  if (ud.dt_cfl > 0) check(ARKStepSetStabilityFn(mem.p, stab_cfl, &ud), "ARKStepSetStabilityFn");
  check(ARKStepSetMaxNumSteps(mem.p, opt.max_steps), "ARKStepSetMaxNumSteps");
  check(ARKStepSetStopTime(mem.p, opt.t_end), "ARKStepSetStopTime");
  if (opt.h0 > 0) check(ARKStepSetInitStep(mem.p, opt.h0), "ARKStepSetInitStep");
  realtype t = 0.0;
  long steps = 0;
  while (t < opt.t_end) {
    mon.tick(t);
    check(ARKStepEvolve(mem.p, opt.t_end, y.get(), &t, ARK_ONE_STEP), "ARKStepEvolve");
    mon.check_steps(++steps, t);
    mon.project(t);
  }
  copy_out(y.get(), c);
  long v = 0, fe = 0, fi = 0;
  check(ARKStepGetNumSteps(mem.p, &v), "ARKStepGetNumSteps");
  k.steps = v;
  check(ARKStepGetNumRhsEvals(mem.p, &fe, &fi), "ARKStepGetNumRhsEvals");
  k.rhs_evals = fe + fi;
  check(ARKStepGetNumJacEvals(mem.p, &v), "ARKStepGetNumJacEvals");
  k.jac_evals = v;
  check(ARKStepGetNumNonlinSolvIters(mem.p, &v), "ARKStepGetNumNonlinSolvIters");
  k.nonlinear_iterations = v;
  k.linear_solves = v;  // a direct solver: one solve per Newton iteration
  check(ARKStepGetNumLinSolvSetups(mem.p, &v), "ARKStepGetNumLinSolvSetups");
  k.factorizations = v;
  check(ARKStepGetNumErrTestFails(mem.p, &v), "ARKStepGetNumErrTestFails");
  k.failed_steps = v;
}

}  // namespace segflux::solvers::detail
