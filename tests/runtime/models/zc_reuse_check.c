/*
 * The runtime's side of hlc_data.zc_reuse (solver_cvode.c, cv_roots): after a step CVODE asks
 * for the crossing functions at the new state, and the runtime lets the model take its reals
 * and derivatives from CVODE's last right-hand side, which must then have been evaluated at
 * that same time, with its derivatives copied into d->xdot. This model checks exactly that
 * whenever it is asked to reuse, and fails the run (an unrecoverable root-function error)
 * otherwise; it counts the calls that reused and those that recomputed in two reals.
 *
 * pos' = vel, vel' = -w^2 pos from pos = 1: the relation "pos > 0", read from the real `pos`
 * as generated crossing functions read reals, changes at t = (k + 1/2) / 2 for w = 2 pi.
 */
#include "hlc_rt.h"
#include "no_time_events.h"

static const hlc_var_info states[] = {
  {"pos_state", NULL, "m", HLC_TYPE_REAL, 0},
  {"vel", NULL, "m/s", HLC_TYPE_REAL, 0},
};
enum { EVAL_T, POS, DPOS, REUSED, RECOMPUTED, NV };
static const hlc_var_info reals[] = {
  {"eval_t", "time of the evaluation the reals are from", "s", HLC_TYPE_REAL, 0},
  {"pos", "the crossing's real", "m", HLC_TYPE_REAL, 0},
  {"dpos", "der(pos_state) as that evaluation computed it", "m/s", HLC_TYPE_REAL, 0},
  {"reused", "crossing evaluations that reused the last rhs", NULL, HLC_TYPE_REAL, 0},
  {"recomputed", "crossing evaluations that computed everything", NULL, HLC_TYPE_REAL, 0},
};
static const hlc_var_info params[] = {{"w", NULL, "rad/s", HLC_TYPE_REAL, 0}};
static const hlc_real param_defaults[] = {6.283185307179586};
static const hlc_var_info discrete[] = {
  {"changes", "changes of pos > 0", NULL, HLC_TYPE_INTEGER, 0},
  {"cond(0)", "pos > 0", NULL, HLC_TYPE_BOOLEAN, HLC_VAR_NO_OUTPUT},
};
static const hlc_relation_info relations[] = {{"pos > 0", "zc_reuse_check.c:1:1", HLC_REL_STATE}};

static int initialize(hlc_data *d) {
  d->x[0] = 1.0;
  d->x[1] = 0.0;
  d->d[0] = 0;
  d->d[1] = 1;
  d->v[REUSED] = d->v[RECOMPUTED] = 0;
  return 0;
}

static int rhs(hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *xdot) {
  hlc_real w = d->p[0];
  xdot[0] = x[1];
  xdot[1] = -w * w * x[0];
  d->v[EVAL_T] = t;
  d->v[POS] = x[0];
  d->v[DPOS] = xdot[0];
  return 0;
}

static int zero_crossings(hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *g) {
  if (d->zc_reuse) {
    if (d->v[EVAL_T] != t)
      return hlc_set_error(d, -1, "zc_reuse with reals of t = %.17g at t = %.17g",
                           (double)d->v[EVAL_T], (double)t);
    if (d->xdot[0] != d->v[DPOS])
      return hlc_set_error(d, -1, "zc_reuse without that evaluation's derivatives at t = %.17g",
                           (double)t);
    d->v[REUSED] += 1;
  } else {
    rhs(d, t, x, d->xdot);
    d->v[RECOMPUTED] += 1;
  }
  g[0] = hlc_rel_crossing(d, 0, d->v[POS], fabs(d->v[POS]));
  return 0;
}

static int event_update(hlc_data *d, hlc_real t, hlc_real *x) {
  if (!d->guessing) {
    d->d[1] = d->rel[0] != 0;
    d->d[0] = d->pre_d[0] + (d->d[1] != d->pre_d[1] && !d->initial);
  }
  rhs(d, t, x, d->xdot);
  hlc_rel_state(d, 0, d->v[POS], fabs(d->v[POS]), 1);
  return 0;
}

static const hlc_model model = {
  .abi = HLC_RT_ABI,
  .name = "Tests.ZcReuse",
  .n_states = 2, .n_reals = NV, .n_params = 1, .n_discrete = 2, .n_zero_crossings = 1,
  .n_relations = 1,
  .states = states, .reals = reals, .params = params, .param_defaults = param_defaults,
  .discrete = discrete, .relations = relations,
  .experiment = {0.0, 1.5, 0.01, 1e-8},
  .linear_solver = HLC_LS_DENSE,
  .initialize = initialize, .rhs = rhs,
  .zero_crossings = zero_crossings, .event_update = event_update,
  .next_time_event = next_time_event, .check = check,
};

const hlc_model *hlc_model_entry(void) { return &model; }
