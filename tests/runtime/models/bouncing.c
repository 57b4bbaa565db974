/*
 * Bouncing ball: h' = v, v' = -g; when h < 0, reinit(v, -e v) and `bounces` counts.
 * A hand-written hybrid model on the runtime's contract (hlc_rt.h): one state-event relation
 * (h < 0, indicator rel[0] = "-h > 0"), a condition holder with its pre() for the edge, a
 * reinit, and duplicate output rows at events. First impact at t1 = sqrt(2 h0 / g).
 */
#include "hlc_rt.h"
#include "no_time_events.h"

static const hlc_var_info states[] = {
  {"ball.h", "height", "m", HLC_TYPE_REAL, 0},
  {"ball.v", "velocity", "m/s", HLC_TYPE_REAL, 0},
};
static const hlc_var_info params[] = {
  {"g", NULL, "m/s2", HLC_TYPE_REAL, 0},
  {"e", "coefficient of restitution", "1", HLC_TYPE_REAL, 0},
  {"h0", NULL, "m", HLC_TYPE_REAL, 0},
};
static const hlc_real param_defaults[] = {9.81, 0.8, 1.0};
static const hlc_var_info discrete[] = {
  {"bounces", NULL, NULL, HLC_TYPE_INTEGER, 0},
  {"cond(0)", "ball.h < 0", NULL, HLC_TYPE_BOOLEAN, HLC_VAR_NO_OUTPUT},
};
static const hlc_relation_info relations[] = {{"ball.h < 0", "bouncing.c:1:1", HLC_REL_STATE}};

static int initialize(hlc_data *d) {
  d->x[0] = d->p[2];
  d->x[1] = 0;
  d->d[0] = 0;
  d->d[1] = 0;
  return 0;
}

static int rhs(hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *xdot) {
  (void)t;
  xdot[0] = x[1];
  xdot[1] = -d->p[0];
  return 0;
}

static int zero_crossings(hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *g) {
  (void)t;
  g[0] = hlc_rel_crossing(d, 0, -x[0], fabs(x[0]));
  return 0;
}

static int event_update(hlc_data *d, hlc_real t, hlc_real *x) {
  if (!d->guessing) {
    d->d[1] = d->rel[0] != 0 && !d->initial;
    int edge = d->d[1] != 0 && d->pre_d[1] == 0;
    d->d[0] = edge ? d->pre_d[0] + 1 : d->pre_d[0];
    if (edge) hlc_reinit(d, 0, 1, -d->p[1] * x[1]);
  }
  rhs(d, t, x, d->xdot);
  hlc_rel_state(d, 0, -x[0], fabs(x[0]), 1);
  return 0;
}

static const hlc_model model = {
  .abi = HLC_RT_ABI,
  .name = "Tests.Bouncing",
  .n_states = 2, .n_params = 3, .n_discrete = 2, .n_zero_crossings = 1, .n_relations = 1,
  .n_reinits = 1,
  .states = states, .params = params, .param_defaults = param_defaults, .discrete = discrete,
  .relations = relations,
  .experiment = {0.0, 1.5, 0.01, 1e-8},
  .linear_solver = HLC_LS_DENSE,
  .initialize = initialize, .rhs = rhs,
  .zero_crossings = zero_crossings, .event_update = event_update,
  .next_time_event = next_time_event, .check = check,
};

const hlc_model *hlc_model_entry(void) { return &model; }
