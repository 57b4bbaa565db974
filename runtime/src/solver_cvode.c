/*
 * solver_cvode.c -- the simulation driver: CVODE (BDF, Newton) with a dense or KLU sparse
 * linear solver, output on a fixed grid, root finding for zero crossings (cv_roots) and a
 * bounded event iteration, and failure reports that say when, why and what to try. CVODE's
 * vectors get hlc's faster operations (vector_ops.c).
 *
 * Linear solver (descriptor's linear_solver, overridable with hlc_sim_options.linear_solver):
 *   dense   SUNDenseMatrix + SUNLinSol_Dense. Jacobian: the model's (column-major), else CVODE's
 *           difference quotients. A model that only has a CSC Jacobian gets it scattered.
 *   sparse  SUNSparseMatrix (CSC) + SUNLinSol_KLU, pattern from the descriptor (a dense model
 *           forced to sparse gets the full pattern, whose CSC value order equals column-major).
 *           Jacobian: the model's, else column-grouped finite differences on the pattern
 *           (Curtis-Powell-Reid 1974: structurally orthogonal columns share one rhs call); the
 *           iteration matrix I - gamma J formed by linsys_sparse, KLU's pivots kept across
 *           restarts (klu_setup_keep_pivots).
 *   band    SUNBandMatrix + hlc's band LU (linsol_band.c) on the states in reverse
 *           Cuthill-McKee order; the Jacobian as for sparse, scattered into the permuted band.
 *   auto    the descriptor's choice, except that a sparse model whose permuted bandwidth is
 *           small (ml + mu <= BAND_AUTO_WIDTH: chains) gets the band solver.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hlc_rt.h"
#include "hlc_sun_compat.h"
#include "linsol_band.h"
#include "mirror.h"
#include "vector_ops.h"

/* auto: the band solver for a sparse model whose permuted pattern has ml + mu at most this
 * (bench/README.md, "Linear solvers": 8-25 % faster than KLU on the drive chain from 50 to
 * 2,000 states; the wing line, 49 + 48, and the aircraft, 168 + 173, keep KLU) */
enum { BAND_AUTO_WIDTH = 8 };

_Static_assert(sizeof(sunrealtype) == sizeof(hlc_real), "SUNDIALS must use double precision");

typedef struct hlc_stepper {
  hlc_data *d;
  const hlc_model *m;
  hlc_sim_stats *st;          /* statistics and the failure message of the run */
  hlc_result_sink *sink;      /* may be NULL (co-simulation) */
  hlc_experiment run;
  long max_steps;
  int max_iter;
  int sink_open;
  int32_t n;
  int sparse, band;           /* linear solver in use (neither: dense) */
  int32_t *perm, *pinv;       /* band: the states' order (hlc_rcm_order) */
  int32_t ml, mu;             /* band: its bandwidths */
  /* pattern in use (sparse), 0-based CSC */
  int32_t nnz;
  int32_t *colptr, *rowind;   /* owned copies (full pattern for dense models) */
  int model_jac_is_sparse;    /* the model's jacobian() writes CSC values (else column-major) */
  hlc_real *jbuf;             /* the Jacobian's values (sparse: kept for linsys_sparse), or a
                               * scatter buffer (dense or band solver, sparse model jacobian) */
  int32_t *diag;              /* sparse: the position of each column's diagonal entry */
  int have_jac;               /* sparse: jbuf holds a Jacobian */
  /* finite-difference colouring */
  int32_t ngroups;
  int32_t *group_start, *group_cols; /* columns of group g: group_cols[group_start[g] ..] */
  N_Vector ytmp, ftmp;
  long fd_rhs_evals;
  hlc_real *nominal;
  /* hybrid: the values just before an event (left limits), for its first result row */
  hlc_real *left_x, *left_xdot, *left_v, *left_d, *left_rel;
  char sun_msg[1024];
  /* solver */
  SUNContext ctx;
  N_Vector y, atol;
  SUNMatrix A;
  SUNLinearSolver LS;
  void *mem;
  int *rootsfound;
  /* integration state between calls of sim_step_to */
  hlc_real t, t_event, last_event;
  int burst;                  /* consecutive events without time advancing: chattering */
  int klu_fresh;              /* KLU: pivot afresh at the next factorization (after a failure) */
  hlc_real rhs_t;             /* the time of the last rhs evaluation by CVODE */
  int rhs_fresh;              /* d->v and d->xdot are still that evaluation's (cv_roots) */
  long conv_fails;            /* CVODE's convergence failures when klu_fresh was last updated */
  hlc_mirror mirror;          /* KLU: the model's mirror symmetry, where the numbers have it */
  long klu_solves;
  int (*klu_solve)(SUNLinearSolver, SUNMatrix, N_Vector, N_Vector, sunrealtype); /* wrapped */
#ifdef HLC_HAVE_KLU
  /* KLU on the mirror's quotient (mirror.h) while the Jacobian is symmetric */
  sun_klu_symbolic *q_symbolic;
  sun_klu_numeric *q_numeric;
  void *q_ap, *q_ai;          /* the quotient's pattern as KLU's index type */
  sunrealtype *q_ax, *q_x;
  int q_current;              /* the quotient's factors are this setup's (the full ones are not) */
  int q_fresh;                /* pivot the quotient afresh (after a convergence failure) */
  int q_off;                  /* an asymmetric b came: full factors until a symmetric one */
  int full_restart;           /* a restart came since the full factors were last updated */
#endif
} sim;

void hlc_sim_options_default(const hlc_model *m, hlc_sim_options *opt) {
  memset(opt, 0, sizeof *opt);
  opt->run = m->experiment;
  opt->linear_solver = HLC_LINSOL_AUTO;
  opt->max_steps = 100000;
  opt->max_event_iterations = 100;
}

void hlc_sun_error_message(void *user, const char *text) {
  sim *s = user;
  if (!s) return;
  snprintf(s->sun_msg, sizeof s->sun_msg, "%s", text);
  hlc_log(s->d, HLC_LOG_DEBUG, "SUNDIALS: %s", text);
}

HLC_SUN_ERRH_DECL(hlc_cvode_errh)

const char *hlc_sundials_version(void) { return SUNDIALS_VERSION; }

static double now_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ------------------------------------------------------------------------------------------ */
/* callbacks                                                                                   */
/* ------------------------------------------------------------------------------------------ */

static const char *state_name(const hlc_model *m, int32_t i) { return m->states[i].name; }

static int cv_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *ud) {
  sim *s = ud;
  hlc_vectors_sync(); /* every callback that reads CVODE's vectors directly: vector_ops.c */
  hlc_real *f = NV_DATA_S(ydot);
  int rc = s->m->rhs(s->d, t, NV_DATA_S(y), f);
  if (s->m->n_states == 0) f[0] = 0.0; /* the dummy state */
  if (rc != 0) {
    if (!s->d->message[0]) hlc_set_error(s->d, rc, "rhs returned %d", rc);
    return rc < 0 ? -1 : 1;
  }
  for (int32_t i = 0; i < s->n; i++) {
    if (!isfinite(f[i])) {
      hlc_set_error(s->d, 1, "the derivative of %s is %g at t = %.17g", state_name(s->m, i), f[i],
                    (double)t);
      return 1; /* recoverable: CVODE retries with a smaller step, then gives up */
    }
  }
  if (s->m->zero_crossings) { /* for cv_roots: the reals and derivatives of this evaluation */
    memcpy(s->d->xdot, f, sizeof(hlc_real) * (size_t)s->m->n_states);
    s->rhs_t = t;
    s->rhs_fresh = 1;
  }
  return 0;
}

/* The crossing functions at (t, y). After each step CVODE asks for them at the new state,
 * whose time its last right-hand side had too: Newton's last iterate, which differs from the
 * new state by the last correction (converged: a fraction of the error tolerance). Their reals
 * and derivatives are taken from that evaluation, and only the crossings are computed -- with
 * the new state's own values where they read states. That evaluation is half of the root
 * functions' cost (bench/README.md); a sign it gets wrong is one within that correction of
 * zero, and the root search, which evaluates everything at the interpolated states, then
 * places the root within it too. Every other call (the root search, after a restart) computes
 * everything. */
static int cv_roots(sunrealtype t, N_Vector y, sunrealtype *g, void *ud) {
  sim *s = ud;
  hlc_vectors_sync();
  s->d->zc_reuse = s->rhs_fresh && t == s->rhs_t;
  s->rhs_fresh = 0;
  int rc = s->m->zero_crossings(s->d, t, NV_DATA_S(y), g);
  s->d->zc_reuse = 0;
  return rc < 0 ? -1 : 0;
}

static int jac_dense(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud,
                     N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)t1; (void)t2; (void)t3;
  sim *s = ud;
  hlc_vectors_sync();
  s->rhs_fresh = 0; /* the model's reals are about to be the Jacobian's */
  SUNMatZero(J);
  if (!s->model_jac_is_sparse)
    return s->m->jacobian(s->d, t, NV_DATA_S(y), NV_DATA_S(fy), SM_DATA_D(J)) < 0 ? -1 : 0;
  /* model writes CSC values: scatter */
  memset(s->jbuf, 0, sizeof(hlc_real) * (size_t)s->nnz);
  int rc = s->m->jacobian(s->d, t, NV_DATA_S(y), NV_DATA_S(fy), s->jbuf);
  if (rc != 0) return rc < 0 ? -1 : 1;
  hlc_real *a = SM_DATA_D(J);
  for (int32_t j = 0; j < s->n; j++)
    for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++)
      a[(size_t)s->rowind[q] + (size_t)j * (size_t)s->n] = s->jbuf[q];
  return 0;
}

static void load_pattern(sim *s, SUNMatrix J) {
  sunindextype *cp = SUNSparseMatrix_IndexPointers(J);
  sunindextype *ri = SUNSparseMatrix_IndexValues(J);
  for (int32_t j = 0; j <= s->n; j++) cp[j] = s->colptr[j];
  for (int32_t q = 0; q < s->nnz; q++) ri[q] = s->rowind[q];
}

/* The Jacobian's values on the pattern in use (CSC order): the model's, else column-grouped
 * finite differences. */
static int jac_values(sim *s, sunrealtype t, N_Vector y, N_Vector fy, hlc_real *val) {
  hlc_vectors_sync();
  s->rhs_fresh = 0; /* the model's reals are about to be the Jacobian's */
  memset(val, 0, sizeof(hlc_real) * (size_t)s->nnz);
  if (s->m->jacobian) {
    int rc = s->m->jacobian(s->d, t, NV_DATA_S(y), NV_DATA_S(fy), val);
    return rc < 0 ? -1 : rc > 0 ? 1 : 0;
  }
  const hlc_real srur = sqrt(SUN_UNIT_ROUNDOFF);
  hlc_real *yv = NV_DATA_S(y), *yt = NV_DATA_S(s->ytmp), *ft = NV_DATA_S(s->ftmp);
  hlc_real *f0 = NV_DATA_S(fy);
  memcpy(yt, yv, sizeof(hlc_real) * (size_t)s->n);
  for (int32_t g = 0; g < s->ngroups; g++) {
    for (int32_t k = s->group_start[g]; k < s->group_start[g + 1]; k++) {
      int32_t j = s->group_cols[k];
      hlc_real h = srur * fmax(fabs(yv[j]), s->nominal[j]);
      yt[j] = yv[j] + h;
    }
    int rc = s->m->rhs(s->d, t, yt, ft);
    s->fd_rhs_evals++;
    if (rc != 0) return rc < 0 ? -1 : 1;
    for (int32_t k = s->group_start[g]; k < s->group_start[g + 1]; k++) {
      int32_t j = s->group_cols[k];
      hlc_real h = yt[j] - yv[j];
      for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++)
        val[q] = (ft[s->rowind[q]] - f0[s->rowind[q]]) / h;
      yt[j] = yv[j];
    }
  }
  return 0;
}

#ifdef HLC_HAVE_KLU
/* KLU after a restart: SUNLinSolInitialize (CVodeReInit, at every event) makes the next setup
 * analyse the pattern and pivot afresh. The pattern never changes, so the symbolic analysis
 * (fill-reducing order, block triangular form) is kept; and the pivot order too: the setup
 * after a restart refactors, as every setup between restarts does (with SUNDIALS' condition
 * check). A fresh factorization after a restart (its iteration matrix is close to I: a first
 * step is short) picked the same pivots in every seed case: the results are the same bits, and
 * the +20 degC extension's first second 7.9 -> 7.0 s (bench/README.md). Once Newton has failed
 * to converge since the last fresh factorization (`klu_fresh`, set by linsys_sparse), the next
 * setup pivots afresh: the stale pivots that made Newton fail at the drive's stop in 7073580
 * (which kept the first factorization's pivots for the whole run) cannot persist.
 * Row scaling only where pivots are chosen: a factorization with fixed pivots of the matrix
 * with its rows scaled by powers of two gives exactly the solutions of the unscaled one, and
 * KLU's division by each row's largest magnitude only adds a rounding. So the refactorizations
 * neither scale nor check the matrix (KLU's scale -1: its scaling pass and the divisions were
 * 6 % of the -20 degC extension); fresh factorizations scale, for the pivot choice. This setup
 * is SUNLinSolSetup_KLU's otherwise, condition check included. With a mirror (mirror.h) and a
 * symmetric Jacobian it factors the quotient instead, with the same policy. */
enum { KLU_ROW_MAX = 2 }; /* KLU's default scaling: each row by its largest magnitude */
#if defined(SUNDIALS_INT64_T)
typedef SuiteSparse_long klu_index; /* what sun_klu_* take for sunindextype */
#else
typedef int klu_index;
#endif
/* Factor ax on the pattern ap/ai afresh (fresh, or no factors yet), else refactor with the
 * kept pivots and SUNDIALS' condition check. 0 or a SUNLS_* failure. */
static int klu_factor_kept(klu_index *ap, klu_index *ai, sunrealtype *ax, sun_klu_symbolic *sym,
                           sun_klu_numeric **num, sun_klu_common *common, int fresh) {
  if (*num && !fresh) {
    common->scale = -1;
    int ok = sun_klu_refactor(ap, ai, ax, sym, *num, common);
    common->scale = KLU_ROW_MAX;
    if (!ok || !sun_klu_rcond(sym, *num, common)) return SUNLS_PACKAGE_FAIL_REC;
    /* SUNDIALS' condition check: pivot afresh once the factors may be ill-conditioned */
    const sunrealtype small = pow(SUN_UNIT_ROUNDOFF, 2.0 / 3.0);
    if (common->rcond >= small) return 0;
    if (!sun_klu_condest(ap, ax, sym, *num, common)) return SUNLS_PACKAGE_FAIL_REC;
    if (common->condest <= 1 / small) return 0;
  }
  if (*num) sun_klu_free_numeric(num, common);
  *num = sun_klu_factor(ap, ai, ax, sym, common);
  return *num ? 0 : SUNLS_PACKAGE_FAIL_UNREC;
}

/* The full matrix's factors: fresh after a restart that followed a convergence failure. */
static int klu_setup_full(sim *s, SUNLinearSolverContent_KLU c, SUNMatrix A) {
  int fresh = s->full_restart && s->klu_fresh;
  int rc = klu_factor_kept((klu_index *)SUNSparseMatrix_IndexPointers(A),
                           (klu_index *)SUNSparseMatrix_IndexValues(A), SUNSparseMatrix_Data(A),
                           c->symbolic, &c->numeric, &c->common, fresh);
  if (rc == 0 && fresh) s->klu_fresh = 0;
  s->full_restart = 0;
  return c->last_flag = rc;
}

/* While the Jacobian is symmetric (mirror.h), only the quotient is factored: about half the
 * work of the full matrix, whose factors follow when a solve needs them (an asymmetric b). */
static int klu_setup_quotient(sim *s, SUNLinearSolverContent_KLU c, SUNMatrix A, int restart) {
  hlc_mirror_quotient(&s->mirror, SUNSparseMatrix_Data(A), s->q_ax);
  if (!s->q_symbolic) {
    s->q_symbolic = sun_klu_analyze(s->mirror.ns, s->q_ap, s->q_ai, &c->common);
    if (!s->q_symbolic) return c->last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  }
  int fresh = restart && s->q_fresh;
  int rc = klu_factor_kept(s->q_ap, s->q_ai, s->q_ax, s->q_symbolic, &s->q_numeric, &c->common,
                           fresh);
  if (rc == 0 && fresh) s->q_fresh = 0;
  s->q_current = rc == 0;
  return c->last_flag = rc;
}

static int klu_setup_keep_pivots(SUNLinearSolver S, SUNMatrix A) {
  SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->content;
  sim *s = c->common.user_data;
  c->common.scale = KLU_ROW_MAX;
  s->q_current = 0;
  if (!c->symbolic) return SUNLinSolSetup_KLU(S, A); /* the analysis and a first factorization */
  int restart = c->first_factorize;
  c->first_factorize = 0;
  s->full_restart |= restart;
  if (s->q_ap && s->mirror.jac_symmetric && !s->q_off)
    return klu_setup_quotient(s, c, A, restart);
  return klu_setup_full(s, c, A);
}

/* KLU's solve, exactly symmetric where that is exact arithmetic on the problem (mirror.h): the
 * Jacobian's values equivariant and b symmetric -- on the quotient when this setup factored
 * it, else by averaging the full solution with its mirror image. */
static int klu_solve_mirrored(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b,
                              sunrealtype tol) {
  SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->content;
  sim *s = c->common.user_data;
  hlc_vectors_sync();
  int symmetric = s->mirror.jac_symmetric && hlc_mirror_symmetric(&s->mirror, NV_DATA_S(b));
  s->klu_solves++;
  if (s->q_current && symmetric) {
    hlc_mirror_restrict(&s->mirror, NV_DATA_S(b), s->q_x);
    if (!c->klu_solver(s->q_symbolic, s->q_numeric, s->mirror.ns, 1, s->q_x, &c->common))
      return c->last_flag = SUNLS_PACKAGE_FAIL_REC;
    hlc_mirror_expand(&s->mirror, s->q_x, NV_DATA_S(x));
    return c->last_flag = SUNLS_SUCCESS;
  }
  if (s->q_current) { /* an asymmetric b: the full factors are needed now, and next time */
    int rc = klu_setup_full(s, c, A);
    if (rc != 0) return rc;
    s->q_current = 0;
    s->q_off = 1; /* a symmetric Jacobian with asymmetric loads: do not factor twice per setup */
  } else if (symmetric) {
    s->q_off = 0;
  }
  int rc = s->klu_solve(S, A, x, b, tol);
  if (rc == 0 && symmetric) hlc_mirror_project(&s->mirror, NV_DATA_S(x));
  return rc;
}

/* The quotient's pattern in KLU's index type and its work arrays; 0, or -1 (out of memory). */
static int klu_quotient_alloc(sim *s) {
  const hlc_mirror *mi = &s->mirror;
  klu_index *ap = malloc(sizeof(klu_index) * ((size_t)mi->ns + 1));
  klu_index *ai = malloc(sizeof(klu_index) * (size_t)mi->qnnz);
  s->q_ax = malloc(sizeof(sunrealtype) * (size_t)mi->qnnz);
  s->q_x = malloc(sizeof(sunrealtype) * (size_t)mi->ns);
  s->q_ap = ap;
  s->q_ai = ai;
  if (!ap || !ai || !s->q_ax || !s->q_x) return -1;
  for (int32_t k = 0; k <= mi->ns; k++) ap[k] = mi->qcolptr[k];
  for (int32_t q = 0; q < mi->qnnz; q++) ai[q] = mi->qrowind[q];
  return 0;
}

static void klu_quotient_free(sim *s) {
  if (s->LS && s->sparse) {
    sun_klu_common *common = &((SUNLinearSolverContent_KLU)s->LS->content)->common;
    if (s->q_numeric) sun_klu_free_numeric(&s->q_numeric, common);
    if (s->q_symbolic) sun_klu_free_symbolic(&s->q_symbolic, common);
  }
  free(s->q_ap);
  free(s->q_ai);
  free(s->q_ax);
  free(s->q_x);
  s->q_ap = s->q_ai = NULL;
  s->q_ax = s->q_x = NULL;
}

/* After a convergence failure, the next factorization pivots afresh (klu_setup_keep_pivots). */
static void klu_note_failures(sim *s) {
  long fails = 0;
  if (CVodeGetNumNonlinSolvConvFails(s->mem, &fails) != CV_SUCCESS || fails == s->conv_fails) return;
  s->conv_fails = fails;
  s->klu_fresh = 1;
  s->q_fresh = 1;
  ((SUNLinearSolverContent_KLU)s->LS->content)->first_factorize = 1;
}
#endif

/* The iteration matrix M = I - gamma J for KLU, in one pass over the Jacobian values kept in
 * jbuf (recomputed when CVODE asks: !jok). CVODE's own linear-system function zeroes, copies and
 * saves the sparse matrix and adds I with SUNDIALS' sparse operations, which search every column
 * for its diagonal: 8 % of the -20 degC extension. The same operations per entry (c J, then
 * + 1 on the diagonal), so the same bits. */
static int linsys_sparse(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix A, sunbooleantype jok,
                         sunbooleantype *jcur, sunrealtype gamma, void *ud, N_Vector t1,
                         N_Vector t2, N_Vector t3) {
  (void)t1; (void)t2; (void)t3;
  sim *s = ud;
  if (!jok || !s->have_jac) {
#ifdef HLC_HAVE_KLU
    klu_note_failures(s);
#endif
    int rc = jac_values(s, t, y, fy, s->jbuf);
    if (rc != 0) return rc;
    if (s->mirror.twin) hlc_mirror_check_jacobian(&s->mirror, s->jbuf);
    s->have_jac = 1;
    *jcur = SUNTRUE;
  } else {
    *jcur = SUNFALSE;
  }
  sunrealtype *a = SM_DATA_S(A), c = -gamma;
  for (int32_t q = 0; q < s->nnz; q++) a[q] = c * s->jbuf[q];
  for (int32_t j = 0; j < s->n; j++) a[s->diag[j]] += 1.0;
  return 0;
}

/* J(pinv[i], pinv[j]) = d xdot[i] / d x[j]: the band matrix of the permuted states. */
static int jac_band(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud,
                    N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)t1; (void)t2; (void)t3;
  sim *s = ud;
  int rc = jac_values(s, t, y, fy, s->jbuf);
  if (rc != 0) return rc;
  SUNMatZero(J);
  for (int32_t j = 0; j < s->n; j++) {
    sunindextype pj = s->pinv[j];
    sunrealtype *col = SM_COLUMN_B(J, pj);
    for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++)
      SM_COLUMN_ELEMENT_B(col, s->pinv[s->rowind[q]], pj) = s->jbuf[q];
  }
  return 0;
}

/* Greedy colouring of columns: two columns sharing a row never get the same group. */
static int build_groups(sim *s) {
  int32_t n = s->n;
  int32_t *rowptr = calloc((size_t)n + 1, sizeof(int32_t));
  int32_t *rowcols = malloc(sizeof(int32_t) * (size_t)(s->nnz > 0 ? s->nnz : 1));
  int32_t *fill = calloc((size_t)n + 1, sizeof(int32_t));
  int32_t *color = malloc(sizeof(int32_t) * (size_t)n);
  int32_t *mark = malloc(sizeof(int32_t) * (size_t)n + sizeof(int32_t));
  s->group_start = calloc((size_t)n + 2, sizeof(int32_t));
  s->group_cols = malloc(sizeof(int32_t) * (size_t)n + sizeof(int32_t));
  if (!rowptr || !rowcols || !fill || !color || !mark || !s->group_start || !s->group_cols) {
    free(rowptr); free(rowcols); free(fill); free(color); free(mark);
    return -1;
  }
  for (int32_t q = 0; q < s->nnz; q++) rowptr[s->rowind[q] + 1]++;
  for (int32_t i = 0; i < n; i++) rowptr[i + 1] += rowptr[i];
  for (int32_t j = 0; j < n; j++)
    for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++) {
      int32_t r = s->rowind[q];
      rowcols[rowptr[r] + fill[r]++] = j;
    }
  for (int32_t c = 0; c < n; c++) mark[c] = -1;
  int32_t ncolors = 0;
  for (int32_t j = 0; j < n; j++) {
    for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++) {
      int32_t r = s->rowind[q];
      for (int32_t p = rowptr[r]; p < rowptr[r + 1]; p++) {
        int32_t j2 = rowcols[p];
        if (j2 < j) mark[color[j2]] = j; /* colour used by a conflicting column */
      }
    }
    int32_t c = 0;
    while (mark[c] == j) c++;
    color[j] = c;
    if (c + 1 > ncolors) ncolors = c + 1;
  }
  for (int32_t j = 0; j < n; j++) s->group_start[color[j] + 1]++;
  for (int32_t g = 0; g < ncolors; g++) s->group_start[g + 1] += s->group_start[g];
  memset(fill, 0, sizeof(int32_t) * ((size_t)n + 1));
  for (int32_t j = 0; j < n; j++) s->group_cols[s->group_start[color[j]] + fill[color[j]]++] = j;
  s->ngroups = ncolors;
  free(rowptr); free(rowcols); free(fill); free(color); free(mark);
  return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* failure reports                                                                             */
/* ------------------------------------------------------------------------------------------ */

typedef struct flag_text {
  int flag;
  const char *name, *reason, *hint;
} flag_text;

static const flag_text FLAGS[] = {
  {CV_TOO_MUCH_WORK, "CV_TOO_MUCH_WORK", "the solver needed more internal steps than allowed "
   "for one output interval", "the model may be very stiff, chattering between events or "
   "have a solution that explodes; check the trajectory just before this time, or reduce "
   "--interval"},
  {CV_TOO_MUCH_ACC, "CV_TOO_MUCH_ACC", "the requested accuracy cannot be reached",
   "raise --tolerance (e.g. 1e-6)"},
  {CV_ERR_FAILURE, "CV_ERR_FAILURE", "repeated error-test failures (the step size collapsed)",
   "the solution is probably singular or discontinuous here (division by zero, a variable "
   "going to infinity, a missing event); look at the last rows of the result file"},
  {CV_CONV_FAILURE, "CV_CONV_FAILURE", "the Newton iteration failed to converge repeatedly",
   "the Jacobian may be wrong or the solution blows up; check the model near this time"},
  {CV_LINIT_FAIL, "CV_LINIT_FAIL", "the linear solver failed to initialize", "out of memory?"},
  {CV_LSETUP_FAIL, "CV_LSETUP_FAIL", "the linear solver setup failed (singular or non-finite "
   "Jacobian)", "check the model for a structurally singular system or NaN in the Jacobian"},
  {CV_LSOLVE_FAIL, "CV_LSOLVE_FAIL", "the linear solve failed", "check the Jacobian"},
  {CV_RHSFUNC_FAIL, "CV_RHSFUNC_FAIL", "the model's right-hand side failed",
   "see the model message above"},
  {CV_FIRST_RHSFUNC_ERR, "CV_FIRST_RHSFUNC_ERR", "the model's right-hand side failed at the "
   "first call", "check the start values and parameters"},
  {CV_REPTD_RHSFUNC_ERR, "CV_REPTD_RHSFUNC_ERR", "the model's right-hand side failed "
   "repeatedly (recoverable errors that did not go away with smaller steps)",
   "see the model message above; a variable may leave its domain here"},
  {CV_UNREC_RHSFUNC_ERR, "CV_UNREC_RHSFUNC_ERR", "the model's right-hand side failed and the "
   "solver could not recover", "see the model message above"},
  {CV_RTFUNC_FAIL, "CV_RTFUNC_FAIL", "the zero-crossing function failed", "see the model message"},
  {CV_TOO_CLOSE, "CV_TOO_CLOSE", "start and stop time are too close", "check --stop-time"},
  {CV_ILL_INPUT, "CV_ILL_INPUT", "illegal solver input", "check the options and tolerances"},
};

/* Append to buf (NUL-terminated, size n) without overflowing; truncation is silent. */
static void append(char *buf, size_t n, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void append(char *buf, size_t n, const char *fmt, ...) {
  size_t used = strlen(buf);
  if (used + 1 >= n) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf + used, n - used, fmt, ap);
  va_end(ap);
}

static void failure_message(sim *s, hlc_sim_stats *st, int flag, hlc_real t) {
  const flag_text *ft = NULL;
  for (size_t i = 0; i < sizeof FLAGS / sizeof FLAGS[0]; i++)
    if (FLAGS[i].flag == flag) ft = &FLAGS[i];
  char *b = st->message;
  size_t n = sizeof st->message;
  b[0] = '\0';
  append(b, n, "simulation failed at t = %.10g: %s (%s, flag %d)", (double)t,
         ft ? ft->reason : "solver error", ft ? ft->name : "CV_?", flag);
  if (s->d->message[0]) append(b, n, "\n  model: %s", s->d->message);
  if (s->sun_msg[0]) append(b, n, "\n  solver: %s", s->sun_msg);
  append(b, n, "\n  hint: %s", ft ? ft->hint : "run with -v for solver messages");
}

/* ------------------------------------------------------------------------------------------ */
/* driver                                                                                      */
/* ------------------------------------------------------------------------------------------ */

static int outputs_at(sim *s, hlc_real t) {
  hlc_data *d = s->d;
  d->t = t;
  s->rhs_fresh = 0;
  int rc;
  if (d->model->outputs) rc = d->model->outputs(d, t, d->x, d->xdot);
  else if (d->model->rhs) rc = d->model->rhs(d, t, d->x, d->xdot);
  else rc = 0;
  return rc;
}

static int emit(sim *s, hlc_result_sink *sink, hlc_sim_stats *st) {
  if (!sink) return HLC_OK;
  int rc = sink->row(sink->ctx, s->d);
  if (rc == HLC_OK) st->output_rows++;
  return rc;
}

/* Add CVODE's counters (since the last (re)start) to the statistics. */
static void add_counters(void *mem, hlc_sim_stats *st) {
  long v = 0;
  if (CVodeGetNumSteps(mem, &v) == CV_SUCCESS) st->steps += v;
  if (CVodeGetNumRhsEvals(mem, &v) == CV_SUCCESS) st->rhs_evals += v;
  if (CVodeGetNumLinRhsEvals(mem, &v) == CV_SUCCESS) st->rhs_evals += v;
  if (CVodeGetNumJacEvals(mem, &v) == CV_SUCCESS) st->jac_evals += v;
  if (CVodeGetNumErrTestFails(mem, &v) == CV_SUCCESS) st->error_test_fails += v;
  if (CVodeGetNumNonlinSolvConvFails(mem, &v) == CV_SUCCESS) st->nonlin_conv_fails += v;
  if (CVodeGetNumLinSolvSetups(mem, &v) == CV_SUCCESS) st->lin_setups += v;
  if (CVodeGetNumNonlinSolvIters(mem, &v) == CV_SUCCESS) st->newton_iters += v;
  if (CVodeGetNumGEvals(mem, &v) == CV_SUCCESS) st->root_evals += v;
}

/* CVodeReInit at (t, y), which zeroes CVODE's counters: they are added to the statistics
 * first, and the convergence failures klu_note_failures compares with start again. */
static int restart(sim *s, hlc_real t) {
  add_counters(s->mem, s->st);
  s->conv_fails = 0;
  int f = CVodeReInit(s->mem, t, s->y);
  hlc_vectors_sync();
  return f;
}

/* Hybrid models: remember the values at an event's left limit. */
static void keep_left(sim *s) {
  const hlc_model *m = s->m;
  hlc_data *d = s->d;
  memcpy(s->left_x, d->x, sizeof(hlc_real) * (size_t)m->n_states);
  memcpy(s->left_xdot, d->xdot, sizeof(hlc_real) * (size_t)m->n_states);
  memcpy(s->left_v, d->v, sizeof(hlc_real) * (size_t)m->n_reals);
  memcpy(s->left_d, d->d, sizeof(hlc_real) * (size_t)m->n_discrete);
  memcpy(s->left_rel, d->rel, sizeof(hlc_real) * (size_t)m->n_relations);
}

/* The row of the left limits (the sink reads d's vectors: point them at the copies). */
static int emit_left(sim *s, hlc_result_sink *sink, hlc_sim_stats *st) {
  hlc_data *d = s->d;
  hlc_real *x = d->x, *xdot = d->xdot, *v = d->v, *dd = d->d;
  d->x = s->left_x;
  d->xdot = s->left_xdot;
  d->v = s->left_v;
  d->d = s->left_d;
  int rc = emit(s, sink, st);
  d->x = x;
  d->xdot = xdot;
  d->v = v;
  d->d = dd;
  return rc;
}

/* An event after which the solver's problem is unchanged -- same discrete values, same state,
 * bit-identical derivatives and reals (a relation that only matters in another mode, e.g. a
 * clutch's sticking limit while it slides) -- needs no restart and no result rows. Call after
 * outputs_at(t). */
static int silent(const sim *s) {
  const hlc_model *m = s->m;
  const hlc_data *d = s->d;
  size_t nx = (size_t)m->n_states * sizeof(hlc_real);
  return memcmp(d->d, s->left_d, (size_t)m->n_discrete * sizeof(hlc_real)) == 0 &&
         memcmp(d->x, s->left_x, nx) == 0 && memcmp(d->xdot, s->left_xdot, nx) == 0 &&
         memcmp(d->v, s->left_v, (size_t)m->n_reals * sizeof(hlc_real)) == 0;
}

/* assert() conditions of a hybrid model at the current values */
static int check_at(sim *s, hlc_real t) {
  return s->m->check ? s->m->check(s->d, t) : 0;
}

/* The next scheduled time event after t (HUGE_VAL: none). */
static hlc_real next_time_event(sim *s, hlc_real t) {
  if (!s->m->next_time_event) return HUGE_VAL;
  s->d->next_time_event = HUGE_VAL;
  s->m->next_time_event(s->d, t);
  return s->d->next_time_event;
}

/* Events that keep firing without time advancing: name the relations that cross. */
static void chattering_report(sim *s, hlc_sim_stats *st, hlc_real t, const int *roots,
                              int state_event) {
  char *b = st->message;
  size_t n = sizeof st->message;
  b[0] = '\0';
  append(b, n, "simulation failed at t = %.10g: 100 events in a row without time advancing "
         "(chattering)", (double)t);
  if (state_event) {
    append(b, n, "; crossing:");
    for (int32_t i = 0, shown = 0; i < s->m->n_zero_crossings && shown < 8; i++)
      if (roots[i]) {
        append(b, n, "%s `%s` at %s", shown++ ? "," : "", s->m->relations[i].label,
               s->m->relations[i].where);
      }
  }
  append(b, n, "\n  hint: a condition that switches back as soon as it has switched (e.g. a "
         "reinit that does not leave the region, or a force that reverses with its own sign)");
}


static void sim_free(sim *s) {
  free(s->colptr);
  free(s->rowind);
  free(s->jbuf);
  free(s->diag);
  free(s->perm);
  free(s->pinv);
  free(s->group_start);
  free(s->group_cols);
  free(s->nominal);
  free(s->left_x);
  hlc_mirror_free(&s->mirror);
  s->d->left_x = s->d->left_v = NULL;
}

/* The experiment hlc_simulate and the stepper accept. */
static int check_run(const hlc_experiment *run, hlc_sim_stats *st) {
  if (!(run->stop_time > run->start_time) || !(run->interval > 0) || !(run->tolerance > 0) ||
      !isfinite(run->stop_time) || !isfinite(run->start_time)) {
    snprintf(st->message, sizeof st->message,
             "bad experiment: start %g, stop %g, interval %g, tolerance %g (need stop > start, "
             "interval > 0, tolerance > 0)", run->start_time, run->stop_time, run->interval,
             run->tolerance);
    return HLC_ERR_USAGE;
  }
  return HLC_OK;
}

/* Initialization at t = start: the model's initialize, the initial event iteration of a hybrid
 * model, the outputs and assertions, then the sink's begin and its first row. */
static int sim_initialize(sim *s) {
  hlc_data *d = s->d;
  const hlc_model *m = s->m;
  hlc_sim_stats *st = s->st;
  hlc_result_sink *sink = s->sink;
  int rc;
  /* a hybrid model without states gets one dummy state (x' = 0): its events still need the
   * solver's root finding and time stops */
  s->n = m->n_states > 0 || !m->event_update ? m->n_states : 1;
  s->t = s->run.start_time;
  d->t = s->run.start_time;
  d->message[0] = '\0';
  { /* the left limits at events: pre() of continuous variables, the first row of an event */
    size_t nx = (size_t)m->n_states, nv = (size_t)m->n_reals, nd = (size_t)m->n_discrete;
    s->left_x = calloc(2 * nx + nv + nd + (size_t)m->n_relations + 1, sizeof(hlc_real));
    if (!s->left_x) return -1;
    s->left_xdot = s->left_x + nx;
    s->left_v = s->left_xdot + nx;
    s->left_d = s->left_v + nv;
    s->left_rel = s->left_d + nd;
    d->left_x = s->left_x;
    d->left_v = s->left_v;
  }
  int irc = m->initialize(d);
  if (irc != 0) {
    snprintf(st->message, sizeof st->message, "initialization failed at t = %g: %s",
             s->run.start_time, d->message[0] ? d->message : "(no message from the model)");
    st->t_end = s->run.start_time;
    return HLC_ERR_INIT;
  }
  if (m->event_update) { /* hybrid: the initial event iteration, initial() = true */
    keep_left(s);         /* pre() of a continuous variable at initialization: its start */
    memcpy(d->pre_d, d->d, sizeof(hlc_real) * (size_t)m->n_discrete);
    memset(d->rel, 0, sizeof(hlc_real) * (size_t)m->n_relations);
    d->initial = 1;
    d->sampling = 1;
    static const char prefix[] = "initialization failed: ";
    memcpy(st->message, prefix, sizeof prefix);
    if (hlc_event_iteration(d, s->run.start_time, s->max_iter, st->message + sizeof prefix - 1,
                            sizeof st->message - sizeof prefix + 1, &st->event_passes) != HLC_OK) {
      st->t_end = s->run.start_time;
      return HLC_ERR_INIT;
    }
    st->message[0] = '\0';
  }
  if (outputs_at(s, s->run.start_time) != 0 || check_at(s, s->run.start_time) != 0) {
    snprintf(st->message, sizeof st->message, "evaluating the model at t = %g failed: %s",
             s->run.start_time, d->message[0] ? d->message : "(no message from the model)");
    return HLC_ERR_INIT;
  }
  if (sink) {
    if ((rc = sink->begin(sink->ctx, d, &s->run)) != HLC_OK) {
      snprintf(st->message, sizeof st->message, "cannot write the result file");
      return rc;
    }
    s->sink_open = 1;
  }
  if (emit(s, sink, st) != HLC_OK) {
    snprintf(st->message, sizeof st->message, "cannot write the result file");
    return HLC_ERR_IO;
  }
  return HLC_OK;
}

/* CVODE, its linear solver and root finding for s->n > 0 states (returns -1 on out of
 * memory, else HLC_OK or HLC_ERR_SIMULATION with the message set). */
static int sim_setup_solver(sim *s, const hlc_sim_options *opt) {
  const hlc_model *m = s->m;
  hlc_data *d = s->d;
  hlc_sim_stats *st = s->st;
  int f;
  int want = opt->linear_solver == HLC_LINSOL_AUTO
                 ? (m->linear_solver == HLC_LS_SPARSE ? HLC_LINSOL_SPARSE : HLC_LINSOL_DENSE)
                 : opt->linear_solver;
#ifndef HLC_HAVE_KLU
  if (want == HLC_LINSOL_SPARSE) {
    hlc_log(d, HLC_LOG_WARNING, "this runtime was built without KLU: using the dense solver");
    want = HLC_LINSOL_DENSE;
  }
#endif
  s->nominal = malloc(sizeof(hlc_real) * (size_t)s->n);
  if (!s->nominal) return -1;
  for (int32_t i = 0; i < s->n; i++) {
    hlc_real nom = m->state_nominal ? fabs(m->state_nominal[i]) : 1.0;
    s->nominal[i] = nom > 0 && isfinite(nom) ? nom : 1.0;
  }
  /* pattern in use */
  if (m->linear_solver == HLC_LS_SPARSE) {
    s->nnz = m->jac_nnz;
    s->model_jac_is_sparse = 1;
  } else {
    s->nnz = s->n * s->n; /* full pattern: CSC value order == column-major */
    s->model_jac_is_sparse = 0;
  }
  s->sparse = want == HLC_LINSOL_SPARSE;
  int auto_band = opt->linear_solver == HLC_LINSOL_AUTO && m->linear_solver == HLC_LS_SPARSE;
  int need_pattern = s->sparse || s->model_jac_is_sparse || want == HLC_LINSOL_BAND || auto_band;
  if (need_pattern) {
    s->colptr = malloc(sizeof(int32_t) * ((size_t)s->n + 1));
    s->rowind = malloc(sizeof(int32_t) * (size_t)(s->nnz > 0 ? s->nnz : 1));
    if (!s->colptr || !s->rowind) return -1;
    if (m->linear_solver == HLC_LS_SPARSE) {
      memcpy(s->colptr, m->jac_colptr, sizeof(int32_t) * ((size_t)s->n + 1));
      memcpy(s->rowind, m->jac_rowind, sizeof(int32_t) * (size_t)s->nnz);
    } else {
      for (int32_t j = 0; j <= s->n; j++) s->colptr[j] = j * s->n;
      for (int32_t q = 0; q < s->nnz; q++) s->rowind[q] = q % s->n;
    }
  }
  if (want == HLC_LINSOL_BAND || auto_band) {
    s->perm = malloc(sizeof(int32_t) * (size_t)s->n);
    s->pinv = malloc(sizeof(int32_t) * (size_t)s->n);
    if (!s->perm || !s->pinv ||
        hlc_rcm_order(s->n, s->colptr, s->rowind, s->perm, s->pinv, &s->ml, &s->mu) != 0)
      return -1;
    if (auto_band && s->ml + s->mu <= BAND_AUTO_WIDTH) want = HLC_LINSOL_BAND;
    s->band = want == HLC_LINSOL_BAND;
    s->sparse = want == HLC_LINSOL_SPARSE;
  }

  if (HLC_SUN_CONTEXT_CREATE(&s->ctx) != 0) return -1;
  s->y = N_VMake_Serial(s->n, d->x, s->ctx);
  s->atol = N_VNew_Serial(s->n, s->ctx);
  if (!s->y || !s->atol) return -1;
  hlc_install_vector_ops(s->y);
  /* absolute tolerance: 10% of the relative one on the nominal scale (like DASSL in Dymola, whose
   * results hlc is compared with, it keeps small signals -- a creeping gear -- accurate) */
  for (int32_t i = 0; i < s->n; i++) NV_Ith_S(s->atol, i) = 0.1 * s->run.tolerance * s->nominal[i];
  s->mem = CVodeCreate(CV_BDF, s->ctx);
  if (!s->mem) return -1;
  HLC_SUN_ERRH_INSTALL(s->ctx, s->mem, hlc_cvode_errh, s);
  f = CVodeInit(s->mem, cv_rhs, s->run.start_time, s->y);
  if (f == CV_SUCCESS) f = CVodeSetUserData(s->mem, s);
  if (f == CV_SUCCESS) f = CVodeSVtolerances(s->mem, s->run.tolerance, s->atol);
  if (f == CV_SUCCESS) f = CVodeSetMaxNumSteps(s->mem, s->max_steps);
  if (f == CV_SUCCESS) f = CVodeSetStopTime(s->mem, s->run.stop_time);
  /* BDF of order 3-5 is unstable for lightly damped modes near the imaginary axis: the shafts'
   * torsion modes made CVODE hold steps of 0.3 ms for seconds (error-test failures at order 4).
   * Its stability-limit detection lowers the order instead: the aircraft's -55 degC extension
   * 111,729 -> 31,292 steps (bench/README.md). */
  if (f == CV_SUCCESS) f = CVodeSetStabLimDet(s->mem, SUNTRUE);
  if (f != CV_SUCCESS) {
    failure_message(s, st, f, s->run.start_time);
    return HLC_ERR_SIMULATION;
  }
  if (s->band) {
    s->A = SUNBandMatrix(s->n, s->mu, s->ml, s->ctx);
    if (!s->A) return -1;
    s->LS = hlc_band_solver(s->n, s->ml, s->mu, s->perm, s->ctx);
    st->linear_solver = "band";
    s->jbuf = malloc(sizeof(hlc_real) * (size_t)(s->nnz > 0 ? s->nnz : 1));
    if (!s->jbuf) return -1;
    if (!m->jacobian) {
      s->ytmp = N_VNew_Serial(s->n, s->ctx);
      s->ftmp = N_VNew_Serial(s->n, s->ctx);
      if (!s->ytmp || !s->ftmp || build_groups(s) != 0) return -1;
    }
    int32_t moved = 0;
    for (int32_t k = 0; k < s->n; k++) moved += s->perm[k] != k;
    hlc_log(d, HLC_LOG_INFO, "band linear solver: bandwidths %d (lower), %d (upper) for %d "
            "states in %s order", (int)s->ml, (int)s->mu, (int)s->n,
            moved ? "reverse Cuthill-McKee" : "the model's");
  } else if (s->sparse) {
#ifdef HLC_HAVE_KLU
    s->A = SUNSparseMatrix(s->n, s->n, s->nnz, CSC_MAT, s->ctx);
    s->jbuf = malloc(sizeof(hlc_real) * (size_t)s->nnz);
    s->diag = malloc(sizeof(int32_t) * (size_t)s->n);
    if (!s->A || !s->jbuf || !s->diag) return -1;
    load_pattern(s, s->A); /* the pattern (with its full diagonal) never changes */
    for (int32_t j = 0; j < s->n; j++) {
      s->diag[j] = -1;
      for (int32_t q = s->colptr[j]; q < s->colptr[j + 1]; q++)
        if (s->rowind[q] == j) s->diag[j] = q;
      if (s->diag[j] < 0) return -1; /* hlc_data_new checked the pattern: cannot happen */
    }
    s->LS = SUNLinSol_KLU(s->y, s->A, s->ctx);
    if (!s->LS) return -1;
    s->LS->ops->setup = klu_setup_keep_pivots;
    ((SUNLinearSolverContent_KLU)s->LS->content)->common.user_data = s;
    /* AMD, not SUNDIALS' default COLAMD: the aircraft's iteration matrix (326 states, 8,222
     * nonzeros) gets 9.7k instead of 13.5k nonzeros in L + U, refactorization 90 instead of
     * 110 us, a solve 8.5 instead of 10.6 us (bench/README.md) */
    if (SUNLinSol_KLUSetOrdering(s->LS, 0) != 0) return -1;
    st->linear_solver = "klu";
    int mirrored = hlc_mirror_init(&s->mirror, m->state_mirror, s->n, s->colptr, s->rowind,
                                   s->nnz);
    if (mirrored < 0) return -1;
    if (mirrored) {
      s->klu_solve = s->LS->ops->solve;
      s->LS->ops->solve = klu_solve_mirrored;
      if (klu_quotient_alloc(s) != 0) return -1;
    }
    if (!m->jacobian) {
      s->ytmp = N_VNew_Serial(s->n, s->ctx);
      s->ftmp = N_VNew_Serial(s->n, s->ctx);
      if (!s->ytmp || !s->ftmp || build_groups(s) != 0) return -1;
      hlc_log(d, HLC_LOG_INFO, "sparse finite-difference Jacobian: %d column groups for %d states",
              (int)s->ngroups, (int)s->n);
    }
#endif
  } else {
    s->A = SUNDenseMatrix(s->n, s->n, s->ctx);
    if (!s->A) return -1;
    s->LS = SUNLinSol_Dense(s->y, s->A, s->ctx);
    st->linear_solver = "dense";
    if (m->jacobian && s->model_jac_is_sparse) {
      s->jbuf = malloc(sizeof(hlc_real) * (size_t)s->nnz);
      if (!s->jbuf) return -1;
    }
  }
  if (!s->LS) return -1;
  f = CVodeSetLinearSolver(s->mem, s->LS, s->A);
  if (f == CV_SUCCESS && s->band) f = CVodeSetJacFn(s->mem, jac_band);
  else if (f == CV_SUCCESS && s->sparse) f = CVodeSetLinSysFn(s->mem, linsys_sparse);
  else if (f == CV_SUCCESS && m->jacobian) f = CVodeSetJacFn(s->mem, jac_dense);
  if (f == CV_SUCCESS && m->n_zero_crossings > 0) {
    f = CVodeRootInit(s->mem, m->n_zero_crossings, cv_roots);
    s->rootsfound = calloc((size_t)m->n_zero_crossings, sizeof(int));
    if (!s->rootsfound) return -1;
  }
  if (f != CV_SUCCESS) {
    failure_message(s, st, f, s->run.start_time);
    return HLC_ERR_SIMULATION;
  }
  s->t_event = next_time_event(s, s->t);
  s->last_event = -HUGE_VAL;
  s->burst = 0;
  return HLC_OK;
}

static int oom(sim *s) {
  snprintf(s->st->message, sizeof s->st->message,
           "out of memory setting up the solver for %d states", (int)s->n);
  return HLC_ERR_SIMULATION;
}

/* Integrate from s->t to tout (<= stop time), handling every event on the way: each event
 * gives its rows before and after (silent ones none), then a row at tout unless an event at
 * tout stands for it. Returns HLC_OK (also after terminate(): s->st->terminated), or an error
 * code with the message set. */
static int sim_step_to(sim *s, hlc_real tout) {
  const hlc_model *m = s->m;
  hlc_data *d = s->d;
  hlc_sim_stats *st = s->st;
  hlc_result_sink *sink = s->sink;
  void *mem = s->mem;
  int rc = HLC_OK, f;
  hlc_real t = s->t;
  for (;;) {
    d->message[0] = '\0';
    s->sun_msg[0] = '\0';
    f = CVodeSetStopTime(mem, s->t_event < s->run.stop_time ? s->t_event : s->run.stop_time);
    if (f == CV_SUCCESS) {
      d->frozen = 1; /* between events: cached linear systems need no checks (hlc_lu_current) */
      d->epoch += 1;
      f = CVode(mem, tout, s->y, &t, CV_NORMAL);
      hlc_vectors_sync(); /* nothing stays queued outside CVODE (vector_ops.c) */
      d->frozen = 0;
    }
    if (f < 0) {
      sunrealtype tcur = t;
      CVodeGetCurrentTime(mem, &tcur);
      failure_message(s, st, f, tcur);
      st->t_end = tcur;
      /* last accepted solver state as a final row, so the result shows where it went wrong */
      if (tcur > d->t && CVodeGetDky(mem, tcur, 0, s->y) == CV_SUCCESS) {
        hlc_vectors_sync();
        char keep[sizeof d->message];
        memcpy(keep, d->message, sizeof keep);
        if (outputs_at(s, tcur) == 0) emit(s, sink, st);
        memcpy(d->message, keep, sizeof keep);
      }
      s->t = tcur;
      return HLC_ERR_SIMULATION;
    }
    s->t = t;
    int time_event = s->t_event <= s->run.stop_time && t >= s->t_event - HLC_TIME_EPS(s->t_event);
    if (f == CV_ROOT_RETURN || time_event) {
      /* event: keep the left limits, iterate, then rows before and after, restart */
      if (time_event && f != CV_ROOT_RETURN) t = s->t = s->t_event;
      if (outputs_at(s, t) != 0) goto ev_fail;
      keep_left(s);
      if (f == CV_ROOT_RETURN) {
        CVodeGetRootInfo(mem, s->rootsfound);
        for (int32_t i = 0; i < m->n_zero_crossings; i++) /* the crossing decides */
          if (s->rootsfound[i]) {
            d->rel[i] = s->rootsfound[i] > 0 ? 1.0 : 0.0;
            hlc_log(d, HLC_LOG_DEBUG, "state event t = %.12g: `%s` -> %g", (double)t,
                    m->relations[i].label, (double)d->rel[i]);
          }
      }
      d->sampling = time_event;
      /* a silent event (below) does not count: clusters of crossings 1e-11 s apart in
       * sliding elements are not chattering when none of them changes anything */
      int burst_before = s->burst;
      hlc_real last_before = s->last_event;
      s->burst = t - s->last_event <= 1e-10 * fmax(1.0, fabs(t)) ? s->burst + 1 : 0;
      s->last_event = t;
      if (s->burst >= 100) {
        chattering_report(s, st, t, s->rootsfound, f == CV_ROOT_RETURN);
        st->t_end = t;
        return HLC_ERR_SIMULATION;
      }
      if (hlc_event_iteration(d, t, s->max_iter, st->message, sizeof st->message,
                              &st->event_passes) != HLC_OK) {
        st->t_end = t;
        return HLC_ERR_SIMULATION;
      }
      if (outputs_at(s, t) != 0) goto ev_fail;
      if (!time_event && silent(s)) { /* nothing the solver sees changed: carry on */
        st->silent_events++;
        s->burst = burst_before;
        s->last_event = last_before;
        continue;
      }
      if ((rc = emit_left(s, sink, st)) != HLC_OK) goto ev_fail;
      st->events++;
      if (f == CV_ROOT_RETURN) st->state_events++;
      else st->time_events++;
      /* the right limits were computed for the silence check above */
      if ((rc = emit(s, sink, st)) != HLC_OK || check_at(s, t) != 0) goto ev_fail;
      if (d->terminate) {
        st->t_end = t;
        st->terminated = 1;
        snprintf(st->message, sizeof st->message, "terminate() at t = %.10g: %s", (double)t,
                 d->terminate_message);
        return HLC_OK;
      }
      if ((f = restart(s, t)) != CV_SUCCESS) {
        failure_message(s, st, f, t);
        return HLC_ERR_SIMULATION;
      }
      s->t_event = next_time_event(s, t);
      if (t >= tout - HLC_TIME_EPS(tout)) return HLC_OK; /* the event rows stand for tout */
      continue;
    }
    if (outputs_at(s, t) != 0) {
      snprintf(st->message, sizeof st->message, "simulation failed at t = %.10g: %s",
               (double)t, d->message);
      st->t_end = t;
      return HLC_ERR_SIMULATION;
    }
    if (emit(s, sink, st) != HLC_OK) {
      snprintf(st->message, sizeof st->message, "cannot write the result file");
      return HLC_ERR_IO;
    }
    if (check_at(s, t) != 0) { /* after the row: the result shows the failing values */
      snprintf(st->message, sizeof st->message, "simulation failed at t = %.10g: %s",
               (double)t, d->message);
      st->t_end = t;
      return HLC_ERR_SIMULATION;
    }
    return HLC_OK;
  }
ev_fail:
  if (rc == HLC_OK) {
    snprintf(st->message, sizeof st->message, "simulation failed at t = %.10g: event handling "
             "failed: %s", (double)t, d->message[0] ? d->message : "(no message)");
    rc = HLC_ERR_SIMULATION;
  }
  st->t_end = t;
  return rc;
}

/* terminal() holds in a last event iteration (after a successful run to the stop time). */
static int sim_terminal(sim *s) {
  s->st->t_end = s->t;
  if (!s->m->event_update) return HLC_OK;
  s->d->terminal = 1;
  if (hlc_event_iteration(s->d, s->t, s->max_iter, s->st->message, sizeof s->st->message,
                          &s->st->event_passes) != HLC_OK)
    return HLC_ERR_SIMULATION;
  return HLC_OK;
}

/* Counters, the sink's end, and every solver resource; returns the final status. */
static int sim_finish(sim *s, int rc) {
  hlc_sim_stats *st = s->st;
  hlc_result_sink *sink = s->sink;
  if (s->mem) {
    add_counters(s->mem, st);
    st->rhs_evals += s->fd_rhs_evals;
  }
  if (s->sink_open) {
    int erc = sink->end(sink->ctx, s->d, rc);
    if (erc != HLC_OK && rc == HLC_OK) {
      snprintf(st->message, sizeof st->message, "cannot finish the result file");
      rc = HLC_ERR_IO;
    }
  } else if (sink && sink->end) {
    sink->end(sink->ctx, s->d, rc);
  }
  if (s->mem) CVodeFree(&s->mem);
  if (s->LS && s->band) {
    long all = 0, exchanged = 0;
    hlc_band_counts(s->LS, &all, &exchanged);
    hlc_log(s->d, HLC_LOG_INFO, "band linear solver: %ld factorizations, %ld with row exchanges",
            all, exchanged);
  }
  if (s->mirror.twin)
    hlc_log(s->d, HLC_LOG_INFO, "mirror symmetry: %ld of %ld linear solves kept exactly "
            "symmetric", s->mirror.projected, s->klu_solves);
#ifdef HLC_HAVE_KLU
  klu_quotient_free(s);
#endif
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  if (s->y) N_VDestroy(s->y);
  if (s->atol) N_VDestroy(s->atol);
  if (s->ytmp) N_VDestroy(s->ytmp);
  if (s->ftmp) N_VDestroy(s->ftmp);
  if (s->ctx) SUNContext_Free(&s->ctx);
  free(s->rootsfound);
  s->rootsfound = NULL;
  sim_free(s);
  return rc;
}

static void sim_start(sim *s, hlc_data *d, const hlc_sim_options *opt, hlc_result_sink *sink,
                      hlc_sim_stats *st) {
  memset(s, 0, sizeof *s);
  s->d = d;
  s->m = d->model;
  s->st = st;
  s->sink = sink;
  s->run = opt->run;
  s->max_steps = opt->max_steps > 0 ? opt->max_steps : 100000;
  s->max_iter = opt->max_event_iterations > 0 ? opt->max_event_iterations : 100;
}

int hlc_simulate(hlc_data *d, const hlc_sim_options *opt, hlc_result_sink *sink,
                 hlc_sim_stats *st) {
  const hlc_model *m = d->model;
  hlc_sim_options defaults;
  if (!opt) {
    hlc_sim_options_default(m, &defaults);
    opt = &defaults;
  }
  memset(st, 0, sizeof *st);
  double wall0 = now_seconds();
  st->linear_solver = "none";
  if (hlc_model_validate(m, st->message, sizeof st->message) != HLC_OK) {
    if (sink && sink->end) sink->end(sink->ctx, d, HLC_ERR_MODEL);
    return HLC_ERR_MODEL;
  }
  if (check_run(&opt->run, st) != HLC_OK) return HLC_ERR_USAGE;

  sim S;
  sim *s = &S;
  sim_start(s, d, opt, sink, st);
  hlc_experiment run = s->run;
  long nint;
  int rc = sim_initialize(s);
  if (rc < 0) rc = oom(s);
  if (rc != HLC_OK) goto done;

  /* output grid: start + k*interval, and stop */
  double span = run.stop_time - run.start_time;
  nint = (long)floor(span / run.interval + 1e-9);
  if (run.start_time + (double)nint * run.interval < run.stop_time - 1e-12 * fmax(1.0, fabs(run.stop_time)))
    nint++;
  if (nint < 1) nint = 1;
  if (nint > 100000000L) {
    snprintf(st->message, sizeof st->message, "interval %g gives more than 1e8 output points",
             run.interval);
    rc = HLC_ERR_USAGE;
    goto done;
  }

  if (s->n == 0) {
    /* no states: evaluate on the grid only */
    for (long k = 1; k <= nint; k++) {
      hlc_real t = k == nint ? run.stop_time : run.start_time + (double)k * run.interval;
      d->message[0] = '\0';
      if (outputs_at(s, t) != 0) {
        snprintf(st->message, sizeof st->message, "simulation failed at t = %.10g: %s", t,
                 d->message);
        st->t_end = t;
        rc = HLC_ERR_SIMULATION;
        goto done;
      }
      if (emit(s, sink, st) != HLC_OK) {
        snprintf(st->message, sizeof st->message, "cannot write the result file");
        rc = HLC_ERR_IO;
        goto done;
      }
    }
    st->t_end = run.stop_time;
    goto done;
  }

  rc = sim_setup_solver(s, opt);
  if (rc < 0) rc = oom(s);
  if (rc != HLC_OK) goto done;

  for (long k = 1; k <= nint; k++) {
    hlc_real tout = k == nint ? run.stop_time : run.start_time + (double)k * run.interval;
    if (tout > run.stop_time) tout = run.stop_time;
    if ((rc = sim_step_to(s, tout)) != HLC_OK || st->terminated) goto done;
  }
  rc = sim_terminal(s);

done:
  rc = sim_finish(s, rc);
  st->wall_seconds = now_seconds() - wall0;
  return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* stepper (co-simulation): the same initialization, integration and event handling           */
/* ------------------------------------------------------------------------------------------ */

int hlc_stepper_begin(hlc_data *d, const hlc_sim_options *opt, hlc_stepper **out,
                      hlc_sim_stats *st) {
  *out = NULL;
  memset(st, 0, sizeof *st);
  st->linear_solver = "none";
  if (hlc_model_validate(d->model, st->message, sizeof st->message) != HLC_OK)
    return HLC_ERR_MODEL;
  if (check_run(&opt->run, st) != HLC_OK) return HLC_ERR_USAGE;
  sim *s = malloc(sizeof *s);
  if (!s) {
    snprintf(st->message, sizeof st->message, "out of memory");
    return HLC_ERR_SIMULATION;
  }
  sim_start(s, d, opt, NULL, st);
  int rc = sim_initialize(s);
  if (rc == HLC_OK && s->n == 0) {
    snprintf(st->message, sizeof st->message, "the model has no states: nothing to integrate");
    rc = HLC_ERR_MODEL;
  }
  if (rc == HLC_OK) rc = sim_setup_solver(s, opt);
  if (rc < 0) rc = oom(s);
  if (rc != HLC_OK) {
    sim_finish(s, rc);
    free(s);
    return rc;
  }
  *out = s;
  return HLC_OK;
}

int hlc_stepper_step_to(hlc_stepper *s, hlc_real tout) {
  if (!(tout <= s->run.stop_time)) {
    snprintf(s->st->message, sizeof s->st->message,
             "step to t = %.17g is beyond the stop time %.17g", (double)tout,
             (double)s->run.stop_time);
    return HLC_ERR_USAGE;
  }
  if (s->st->terminated) return HLC_OK;
  if (!(tout > s->t)) return HLC_OK;
  return sim_step_to(s, tout);
}

hlc_real hlc_stepper_time(const hlc_stepper *s) { return s->t; }

int hlc_stepper_restart(hlc_stepper *s) {
  hlc_data *d = s->d;
  hlc_sim_stats *st = s->st;
  d->message[0] = '\0';
  if (s->m->event_update) {
    if (outputs_at(s, s->t) != 0) goto fail;
    keep_left(s);
    d->sampling = 0;
    if (hlc_event_iteration(d, s->t, s->max_iter, st->message, sizeof st->message,
                            &st->event_passes) != HLC_OK)
      return HLC_ERR_SIMULATION;
  }
  if (outputs_at(s, s->t) != 0) goto fail;
  int f = restart(s, s->t);
  if (f != CV_SUCCESS) {
    failure_message(s, st, f, s->t);
    return HLC_ERR_SIMULATION;
  }
  s->t_event = next_time_event(s, s->t);
  return HLC_OK;
fail:
  snprintf(st->message, sizeof st->message, "evaluating the model at t = %.10g failed: %s",
           (double)s->t, d->message[0] ? d->message : "(no message from the model)");
  return HLC_ERR_SIMULATION;
}

int hlc_stepper_end(hlc_stepper *s, int terminal) {
  int rc = HLC_OK;
  if (terminal && !s->st->terminated) rc = sim_terminal(s);
  rc = sim_finish(s, rc);
  free(s);
  return rc;
}
