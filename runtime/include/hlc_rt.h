/*
 * hlc_rt.h -- the contract between generated model code and the hlc runtime.
 *
 * This is the ONLY interface between the two sides. Generated code includes this header (and
 * nothing from SUNDIALS), fills one `hlc_model` descriptor and exports it through
 * `hlc_model_entry()`. The runtime never includes generated headers. Bump HLC_RT_ABI on any
 * change to a struct layout or a function-pointer signature below.
 *
 * ---------------------------------------------------------------------------------------------
 * Vector layout (all owned by one `hlc_data` instance, allocated by the runtime)
 * ---------------------------------------------------------------------------------------------
 *   x[n_states]          continuous states, in descriptor order (states[i] names x[i])
 *   xdot[n_states]       their time derivatives; derivatives[i] (optional) names xdot[i]
 *   v[n_reals]           real algebraic / computed variables (reals[i] names v[i])
 *   p[n_params]          parameters, stored as reals whatever their declared type
 *                        (Integer/Boolean parameters hold integral values; Boolean: 0 or 1)
 *   d[n_discrete]        discrete variables (Real, Integer or Boolean 0/1 values, as doubles)
 *   pre_d[n_discrete]    their pre() values: the values before the current event
 *   rel[n_relations]     relation indicators (0/1): the relations outside noEvent, frozen
 *                        between events; state events first (zero crossing k is relation k)
 *   g[n_zero_crossings]  zero-crossing function values
 *   work                 model-private scratch, `work_bytes` bytes, zero-initialised
 *
 * The model functions receive the state and derivative vectors as explicit pointers (they point
 * straight into the solver's vectors, so nothing is copied); everything else is reached through
 * the `hlc_data*`. A model never keeps global mutable state: all of it lives in hlc_data, so
 * several instances of one model can run side by side (FMU instances, parallel cases via cffi).
 *
 * Output order (CSV columns after `time`, MAT data_2 rows after time):
 *   states, derivatives (only if `derivatives` != NULL), reals, discrete, then aliases.
 *   Entries flagged HLC_VAR_NO_OUTPUT are skipped. Parameters go to MAT data_1 only.
 *
 * Jacobian (d xdot / d x), n = n_states:
 *   HLC_LS_DENSE  `jacobian` writes J in column-major order: jac[i + j*n] = d xdot[i] / d x[j].
 *                 The runtime zeroes the buffer first, so only nonzeros need to be written.
 *                 If `jacobian` is NULL, CVODE's internal difference quotients are used.
 *   HLC_LS_SPARSE CSC pattern in jac_colptr[n+1] / jac_rowind[jac_nnz] (0-based, row indices
 *                 strictly increasing within a column) and `jacobian` writes jac[k] for entry k
 *                 of the pattern. EVERY diagonal entry (j, j) must be in the pattern, even when
 *                 its value is structurally 0 (SUNDIALS reallocates otherwise: 8x slower).
 *                 If `jacobian` is NULL, the runtime uses column-grouped finite differences
 *                 on the pattern.
 *
 * Mirror symmetry (`state_mirror`, optional): a permutation P of the states with P = P^-1 that
 *   maps the Jacobian pattern onto itself (hlc/codegen/symmetry.py: an aircraft's left and right
 *   wings). Nothing else is assumed: the KLU solver keeps the trajectory exactly symmetric
 *   only while the numbers are -- the Jacobian's values with J[P i][P j] == J[i][j] (to 1e-12
 *   relative: rounding), the right-hand side of a linear solve with b[P i] == b[i] exactly --
 *   and solves as usual otherwise (runtime/src/mirror.c).
 *
 * Return codes of model functions: 0 = success, > 0 = recoverable failure (the solver retries
 * with a smaller step, e.g. a domain error it can step back from), < 0 = unrecoverable failure.
 * On failure, write a message with hlc_set_error(d, ...) so the user sees why.
 */
#ifndef HLC_RT_H
#define HLC_RT_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>   /* generated code includes only this header and uses libm */
#include <stdio.h>

#define HLC_RT_ABI 6

#ifdef __cplusplus
extern "C" {
#endif

typedef double hlc_real;  /* == sunrealtype (double precision builds only; checked at compile time) */
typedef int32_t hlc_int;

/* Declared type of a variable or parameter. */
enum { HLC_TYPE_REAL = 0, HLC_TYPE_INTEGER = 1, HLC_TYPE_BOOLEAN = 2 };

/* Flags of a variable or parameter (bitwise or). */
enum {
  HLC_VAR_NO_OUTPUT = 1 << 0,  /* internal: not written to result files */
  HLC_PARAM_DEPENDENT = 1 << 1 /* parameter computed from others in initialize(); cannot be set */
};

/* Linear solver the descriptor asks for. */
enum { HLC_LS_DENSE = 0, HLC_LS_SPARSE = 1 };

/* What an alias refers to (MAT files store aliases as references, CSV writes the value). */
enum { HLC_KIND_TIME = 0, HLC_KIND_STATE = 1, HLC_KIND_DER = 2, HLC_KIND_REAL = 3,
       HLC_KIND_DISCRETE = 4, HLC_KIND_PARAM = 5 };

typedef struct hlc_var_info {
  const char *name;        /* full hierarchical name, e.g. "seg[1].inertia.phi"; unique */
  const char *description; /* may be NULL */
  const char *unit;        /* may be NULL, e.g. "rad/s" */
  int32_t type;            /* HLC_TYPE_* */
  int32_t flags;           /* HLC_VAR_* / HLC_PARAM_* */
} hlc_var_info;

typedef struct hlc_alias {
  hlc_var_info info;       /* name, description, unit, type, flags of the alias itself */
  int32_t kind;            /* HLC_KIND_*: which vector `index` refers to */
  int32_t index;           /* index into that vector (ignored for HLC_KIND_TIME) */
  int32_t negate;          /* 1: alias = -referenced value */
} hlc_alias;

/* Kinds of relation (hybrid models). */
enum { HLC_REL_STATE = 0, HLC_REL_TIME = 1, HLC_REL_SAMPLE = 2, HLC_REL_INITIAL = 3 };

typedef struct hlc_relation_info {
  const char *label;       /* the relation as written, e.g. "clutch.sa > clutch.tau0_max" */
  const char *where;       /* "file:line:col" of the source */
  int32_t kind;            /* HLC_REL_* */
} hlc_relation_info;

typedef struct hlc_experiment {
  hlc_real start_time, stop_time, interval, tolerance;
} hlc_experiment;

struct hlc_data;

/* Compute consistent initial values at t = d->t from the parameters in d->p: dependent
 * parameters (HLC_PARAM_DEPENDENT) first, then x, v and d. Called once per simulation after
 * parameters were set. */
typedef int (*hlc_initialize_fn)(struct hlc_data *d);
/* xdot = f(t, x); also fills the algebraic variables d->v that the derivatives and the state
 * events' crossing functions need (outputs fills the others). */
typedef int (*hlc_rhs_fn)(struct hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *xdot);
/* Jacobian d xdot / d x at (t, x, xdot = f(t, x)); layout: see top of file. */
typedef int (*hlc_jacobian_fn)(struct hlc_data *d, hlc_real t, const hlc_real *x,
                               const hlc_real *xdot, hlc_real *jac);
/* Fill every output variable (d->v, d->d stay consistent) at (t, x), and xdot. May be NULL:
 * the runtime then calls rhs. */
typedef int (*hlc_outputs_fn)(struct hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *xdot);
/* Hybrid models (all four NULL for continuous ones), DESIGN.md §4:
 * zero_crossings: g[k] = crossing function of state-event relation k at (t, x), with d and rel
 *   frozen; its sign always agrees with rel[k] (hlc_rel_crossing). With d->zc_reuse the reals
 *   and derivatives are not recomputed: d->v and d->xdot are taken as they are.
 * event_update: one pass of the event iteration at time t: the discrete variables from pre_d
 *   and rel (while d->guessing only those that read no relation: the others are the guess),
 *   the pending reinits (hlc_reinit) and terminate() requests, then every real (initialization
 *   blocks while d->initial), then every relation re-evaluated; d->rel_changes counts the
 *   indicators that changed. The runtime repeats passes until rel and d are stable, then applies
 *   the reinits, copies d to pre_d and repeats until d == pre_d (bounded); the first pass of
 *   every such step is a guessing one.
 * next_time_event: d->next_time_event = the earliest scheduled event after t (HUGE_VAL: none).
 * check: assert() conditions at (t, x) with everything computed; warnings are logged once, a
 *   failed error-level assertion returns < 0 with the message set. */
typedef int (*hlc_zero_crossings_fn)(struct hlc_data *d, hlc_real t, const hlc_real *x,
                                     hlc_real *g);
typedef int (*hlc_event_update_fn)(struct hlc_data *d, hlc_real t, hlc_real *x);
typedef int (*hlc_next_time_event_fn)(struct hlc_data *d, hlc_real t);
typedef int (*hlc_check_fn)(struct hlc_data *d, hlc_real t);

typedef struct hlc_model {
  int32_t abi;                   /* must be HLC_RT_ABI */
  const char *name;              /* model name, e.g. "Modelica.Mechanics.Rotational.Examples.First" */
  const char *description;       /* may be NULL */
  const char *generator;         /* e.g. "hlc 0.1.0"; may be NULL */

  int32_t n_states;              /* continuous states */
  int32_t n_reals;               /* real algebraic/computed variables */
  int32_t n_params;              /* parameters (real, integer, Boolean) */
  int32_t n_discrete;            /* integer/Boolean discrete variables (hybrid) */
  int32_t n_zero_crossings;      /* state events: the first n_zero_crossings relations */
  int32_t n_relations;           /* relation indicators (state, time and sample events) */
  int32_t n_reinits;             /* reinit() statements */
  int32_t n_assertions;          /* assert() and terminate() statements */
  int32_t n_aliases;             /* output aliases */

  const hlc_var_info *states;      /* [n_states] */
  const hlc_var_info *derivatives; /* [n_states] or NULL: names of xdot, e.g. "der(inertia.phi)" */
  const hlc_var_info *reals;       /* [n_reals] */
  const hlc_var_info *params;      /* [n_params] */
  const hlc_real *param_defaults;  /* [n_params]; dependent ones are recomputed by initialize */
  const hlc_var_info *discrete;    /* [n_discrete] */
  const hlc_alias *aliases;        /* [n_aliases] */
  const hlc_relation_info *relations; /* [n_relations], for diagnostics */
  const hlc_real *state_nominal;   /* [n_states] or NULL (all 1): absolute tolerance scale */

  hlc_experiment experiment;       /* defaults for the executable */

  int32_t linear_solver;           /* HLC_LS_DENSE or HLC_LS_SPARSE */
  int32_t jac_nnz;                 /* sparse: number of pattern entries */
  const int32_t *jac_colptr;       /* sparse: [n_states + 1] */
  const int32_t *jac_rowind;       /* sparse: [jac_nnz] */
  const int32_t *state_mirror;     /* [n_states] or NULL: a proposed mirror symmetry (an
                                      involution of the states, the twin of each state or the
                                      state itself); the runtime checks the numbers before it
                                      uses it (see "Mirror symmetry" above) */

  size_t work_bytes;               /* size of d->work */

  hlc_initialize_fn initialize;        /* required */
  hlc_rhs_fn rhs;                      /* required when n_states > 0 */
  hlc_jacobian_fn jacobian;            /* optional */
  hlc_outputs_fn outputs;              /* optional */
  hlc_zero_crossings_fn zero_crossings;/* hybrid only */
  hlc_event_update_fn event_update;    /* hybrid only */
  hlc_next_time_event_fn next_time_event; /* hybrid only */
  hlc_check_fn check;                  /* hybrid only */
} hlc_model;

/* One simulation instance: the only mutable state of a model. */
typedef struct hlc_data {
  const hlc_model *model;
  hlc_real t;
  hlc_real *x, *xdot, *v, *p, *g;
  hlc_real *d, *pre_d, *rel;
  /* event iteration state (hybrid models) */
  int32_t initial;                    /* initial() */
  int32_t terminal;                   /* terminal() */
  int32_t sampling;                   /* 1 during the iteration at a time event: sample() */
  int32_t guessing;                   /* first pass of an iteration step (see event_update) */
  int32_t singular_basic;             /* 1: singular locked systems take the basic solution, not
                                         the minimum-norm one (events.c, from a failed step of
                                         the event iteration until the next event) */
  long rel_changes;                   /* relation indicators changed by event_update */
  int32_t frozen;                     /* 1 while the integrator runs between events: discrete
                                         values, relations and parameters cannot change */
  hlc_real epoch;                     /* counts the frozen stretches (hlc_lu_current) */
  int32_t zc_reuse;                   /* 1: zero_crossings takes v and xdot as they are (the
                                         last rhs evaluation, at the Newton iterate just before
                                         the state x it is called with) and computes only the
                                         crossing functions */
  hlc_real next_time_event;           /* written by next_time_event */
  int32_t *reinit_flag, *reinit_state;/* [n_reinits] pending reinits */
  hlc_real *reinit_value;
  int32_t *assert_warned;             /* [n_assertions] warning already logged */
  int32_t terminate;                  /* terminate() requested */
  const hlc_real *left_x, *left_v;    /* x and v just before the current event: pre() of a
                                         continuous variable (runtime-owned, during hlc_simulate) */
  char terminate_message[512];
  void *work;
  void *user;                         /* host pointer, passed back to `log` */
  void (*log)(void *user, int level, const char *message); /* optional host log sink */
  char message[1024];                 /* last error message (hlc_set_error) */
  int32_t *param_order;               /* runtime-private: parameter indices sorted by name */
} hlc_data;

/* Exported by generated code (one model per executable / shared library). */
const hlc_model *hlc_model_entry(void);

/* Generated code reports a failure with: return hlc_set_error(d, -1, "x = %g < 0", x); */
static inline int hlc_set_error(hlc_data *d, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static inline int hlc_set_error(hlc_data *d, int code, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(d->message, sizeof d->message, fmt, ap);
  va_end(ap);
  return code;
}

/* =============================================================================================
 * Runtime API (implemented in runtime/src; used by main_exe.c, cffi hosts and the FMU wrapper)
 * ============================================================================================= */

enum { HLC_LOG_ERROR = 0, HLC_LOG_WARNING = 1, HLC_LOG_INFO = 2, HLC_LOG_DEBUG = 3 };

/* Return codes of the runtime API (also the executable's exit codes). */
enum {
  HLC_OK = 0,
  HLC_ERR_SIMULATION = 1, /* solver or model failure during integration */
  HLC_ERR_USAGE = 2,      /* malformed options, parameter assignments or parameter files */
  HLC_ERR_INIT = 3,       /* initialization failed (model message in d->message) */
  HLC_ERR_IO = 4,         /* result file could not be written */
  HLC_ERR_MODEL = 5       /* invalid descriptor (ABI mismatch, bad pattern, ...) */
};

/* --- model_api.c ----------------------------------------------------------------------------- */
/* Check a descriptor; on failure write a message into err and return HLC_ERR_MODEL. */
int hlc_model_validate(const hlc_model *m, char *err, size_t errlen);
/* Allocate an instance with default parameters (NULL on out-of-memory). */
hlc_data *hlc_data_new(const hlc_model *m);
void hlc_data_free(hlc_data *d);
/* Index of a parameter by exact name, or -1. */
int hlc_find_param(const hlc_data *d, const char *name);
/* Set a parameter by name. Fails (HLC_ERR_USAGE, message in err) for unknown names (with a
 * suggestion), dependent parameters, non-finite values, non-integral Integer values and Boolean
 * values other than 0/1. */
int hlc_set_param(hlc_data *d, const char *name, hlc_real value, char *err, size_t errlen);
/* Output signals (without time), in output order (see top of file). */
typedef struct hlc_output_ref {
  const hlc_var_info *info;
  int32_t kind, index, negate;  /* HLC_KIND_*, index into that vector, 1: value is negated */
  int32_t alias;                /* 1: from the alias table */
} hlc_output_ref;
/* Fill out[] (may be NULL) and return the number of output signals. */
int hlc_output_refs(const hlc_model *m, hlc_output_ref *out);
/* Current value of a signal from d. */
hlc_real hlc_ref_value(const hlc_data *d, int32_t kind, int32_t index);

/* --- params.c -------------------------------------------------------------------------------- */
/* Parse "NAME=VALUE" (VALUE: a number, true or false) and set it. */
int hlc_params_assign(hlc_data *d, const char *assignment, char *err, size_t errlen);
/* Parse a flat JSON object {"name": number|true|false, ...} held in buf[0..len) and set every
 * entry. `source` names the input in messages ("file:line:col: ..."). Never reads outside buf. */
int hlc_params_parse_json(hlc_data *d, const char *source, const char *buf, size_t len,
                          char *err, size_t errlen);
int hlc_params_load_json(hlc_data *d, const char *path, char *err, size_t errlen);

/* --- output.c -------------------------------------------------------------------------------- */
/* Where results go. `row` is called at every output point (and twice at an event: before and
 * after) with d->t, d->x, d->xdot, d->v, d->d current. `end` flushes and closes; it is always
 * called, also after a failure, with the final status. */
typedef struct hlc_result_sink {
  void *ctx;
  int (*begin)(void *ctx, const hlc_data *d, const hlc_experiment *run);
  int (*row)(void *ctx, const hlc_data *d);
  int (*end)(void *ctx, const hlc_data *d, int status);
} hlc_result_sink;

/* Open a file sink; the format comes from the extension (.csv or .mat). */
/* A CSV or MAT result file (by extension); `signals`: comma-separated variable names to write
 * (NULL: all). hlc_output_check_signals reports the first name that is not a variable. */
int hlc_output_open(hlc_result_sink *sink, const char *path, const char *signals, char *err,
                    size_t errlen);
int hlc_output_check_signals(const hlc_model *m, const char *signals, char *err, size_t errlen);

/* --- log.c ----------------------------------------------------------------------------------- */
void hlc_log_set_level(int level);
int hlc_log_level(void);
void hlc_log(const hlc_data *d, int level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* --- events.c -------------------------------------------------------------------------------- */
/* The event iteration of a hybrid model at time t (see event_update above), with d->initial and
 * d->sampling as the caller set them (both end up 0). Returns HLC_OK, or HLC_ERR_SIMULATION with
 * msg naming the discrete variables and relations that kept switching after max_passes. The
 * passes made are added to *passes. */
int hlc_event_iteration(hlc_data *d, hlc_real t, int max_passes, char *msg, size_t len,
                        long *passes);

/* --- solver_cvode.c -------------------------------------------------------------------------- */
enum { HLC_LINSOL_AUTO = 0, HLC_LINSOL_DENSE = 1, HLC_LINSOL_SPARSE = 2, HLC_LINSOL_BAND = 3 };

typedef struct hlc_sim_options {
  hlc_experiment run;       /* used as given: start from hlc_sim_options_default */
  int32_t linear_solver;    /* HLC_LINSOL_AUTO: as the descriptor says */
  long max_steps;           /* per output interval; <= 0: 100000 */
  int32_t max_event_iterations; /* <= 0: 100 */
} hlc_sim_options;

typedef struct hlc_sim_stats {
  long steps, rhs_evals, jac_evals, events, error_test_fails, nonlin_conv_fails;
  long lin_setups, newton_iters; /* CVODE's linear-solver setups (factorizations), iterations */
  long root_evals;          /* evaluations of the zero-crossing functions (root finding) */
  long state_events, time_events;
  long silent_events;       /* crossings after which nothing the solver sees changed */
  long event_passes;        /* evaluations of the model in event iterations (all events) */
  int32_t terminated;       /* the model called terminate(): a normal end before stop time */
  long output_rows;
  double wall_seconds;
  hlc_real t_end;           /* time reached (== stop time on success) */
  const char *linear_solver;/* "dense", "klu" or "none" */
  char message[1400];       /* failure: what, where and a hint */
} hlc_sim_stats;

/* Options from the model's default experiment. */
void hlc_sim_options_default(const hlc_model *m, hlc_sim_options *opt);
/* Initialize (t = start) and integrate d from start to stop, writing rows to sink (may be NULL).
 * Parameters must be set beforehand (hlc_set_param / hlc_params_*). Returns HLC_OK or an
 * HLC_ERR_* code with stats->message explaining it; rows written so far stay in the sink. */
int hlc_simulate(hlc_data *d, const hlc_sim_options *opt, hlc_result_sink *sink,
                 hlc_sim_stats *stats);
/* The same integration one step at a time, for co-simulation (the FMU wrapper): begin
 * initializes d at opt->run.start_time exactly as hlc_simulate does and sets CVODE up (a model
 * without states is refused: HLC_ERR_MODEL); step_to integrates to tout (<= the run's stop
 * time), with every event on the way handled as in hlc_simulate; after the model's parameters
 * (its inputs) were changed between steps, restart runs an event iteration at the current time
 * (hybrid models) and restarts CVODE there. Failures return an HLC_ERR_* code with
 * stats->message set (`stats` must stay valid until end); after terminate() step_to returns
 * HLC_OK with stats->terminated set and does not advance. end (terminal = 1: the terminal()
 * event iteration first) frees the stepper. hlc_simulate is begin + step_to on the output grid
 * + end, so a co-simulation with the output interval as its step gives the same values. */
typedef struct hlc_stepper hlc_stepper;
int hlc_stepper_begin(hlc_data *d, const hlc_sim_options *opt, hlc_stepper **out,
                      hlc_sim_stats *stats);
int hlc_stepper_step_to(hlc_stepper *s, hlc_real tout);
hlc_real hlc_stepper_time(const hlc_stepper *s);
int hlc_stepper_restart(hlc_stepper *s);
int hlc_stepper_end(hlc_stepper *s, int terminal);
/* SUNDIALS version the runtime was compiled against, e.g. "6.4.1". */
const char *hlc_sundials_version(void);

/* =============================================================================================
 * Support for generated code (hlc/codegen): evaluation context, math helpers, equation systems
 * ============================================================================================= */

/* Functions shared between the files of one generated model, hidden from the shared library's
 * dynamic symbol table (only hlc_model_entry and the runtime API are exported). */
#if defined(__GNUC__)
#define HLC_INTERNAL __attribute__((visibility("hidden")))
#else
#define HLC_INTERNAL
#endif

/* Everything one evaluation of generated code reads and writes, passed to its chunk functions.
 * `x`/`xdot` are the vectors of the current call (the solver's own for rhs, d->x/d->xdot for
 * initialize; rhs never writes x). `z`/`r` are the iterate and output of an equation-system
 * callback (NULL elsewhere). */
typedef struct hlc_eval {
  hlc_data *d;
  hlc_real t;
  hlc_real *x, *xdot;
  const hlc_real *z;
  hlc_real *r;
} hlc_eval;

/* --- relations (hybrid models) ------------------------------------------------------------
 * A state-event relation "x > 0" keeps its value inside a band |x| <= HLC_REL_EPS*scale +
 * HLC_REL_ABS (scale = |a| + |b| of "a > b"), so round-off right after an event cannot switch
 * it back; its crossing function is offset by the band on the side it must cross, so its sign
 * always agrees with the indicator. During initialization relations are evaluated exactly. */
#define HLC_REL_EPS 1e-10
#define HLC_REL_ABS 1e-12
#define HLC_TIME_EPS(t) (1e-12 * fmax(1.0, fabs(t)))

static inline hlc_real hlc_rel_band(hlc_real scale) { return HLC_REL_EPS * scale + HLC_REL_ABS; }

static inline void hlc_rel_set(hlc_data *d, int32_t i, hlc_real v) {
  if (d->rel[i] != v) {
    d->rel[i] = v;
    d->rel_changes++;
  }
}

static inline void hlc_rel_state(hlc_data *d, int32_t i, hlc_real x, hlc_real scale, int strict) {
  hlc_real v;
  if (d->initial) v = (strict ? x > 0 : x >= 0) ? 1.0 : 0.0;
  else if (d->rel[i] != 0) v = x > -hlc_rel_band(scale) ? 1.0 : 0.0;
  else v = x > hlc_rel_band(scale) ? 1.0 : 0.0;
  hlc_rel_set(d, i, v);
}

static inline hlc_real hlc_rel_crossing(const hlc_data *d, int32_t i, hlc_real x, hlc_real scale) {
  return d->rel[i] != 0 ? x + hlc_rel_band(scale) : x - hlc_rel_band(scale);
}

/* rate*(t - threshold) > 0, counting the event instant itself as after the threshold */
static inline void hlc_rel_time(hlc_data *d, int32_t i, hlc_real t, hlc_real threshold,
                                hlc_real rate) {
  int after = t >= threshold - HLC_TIME_EPS(threshold);
  hlc_rel_set(d, i, (rate > 0 ? after : !after) ? 1.0 : 0.0);
}

static inline void hlc_rel_sample(hlc_data *d, int32_t i, hlc_real t, hlc_real start,
                                  hlc_real interval) {
  hlc_real v = 0.0;
  if (d->sampling && interval > 0 && t >= start - HLC_TIME_EPS(start)) {
    hlc_real k = floor((t - start) / interval + 0.5);
    v = fabs(t - (start + k * interval)) <= HLC_TIME_EPS(t) ? 1.0 : 0.0;
  }
  hlc_rel_set(d, i, v);
}

static inline void hlc_time_event_at(hlc_data *d, hlc_real t, hlc_real threshold) {
  if (threshold > t + HLC_TIME_EPS(t) && threshold < d->next_time_event)
    d->next_time_event = threshold;
}

static inline void hlc_time_event_sample(hlc_data *d, hlc_real t, hlc_real start,
                                         hlc_real interval) {
  if (!(interval > 0)) return;
  hlc_real next = start;
  if (t >= start - HLC_TIME_EPS(start)) {
    hlc_real k = floor((t - start) / interval + 0.5);
    next = start + k * interval;
    while (next <= t + HLC_TIME_EPS(t)) next = start + (k += 1.0) * interval;
  }
  if (next < d->next_time_event) d->next_time_event = next;
}

static inline void hlc_reinit(hlc_data *d, int32_t k, int32_t state, hlc_real value) {
  d->reinit_flag[k] = 1;
  d->reinit_state[k] = state;
  d->reinit_value[k] = value;
}

static inline void hlc_request_terminate(hlc_data *d, const char *message, const char *where) {
  if (!d->terminate)
    snprintf(d->terminate_message, sizeof d->terminate_message, "%s (%s)", message, where);
  d->terminate = 1;
}

/* A failed assert(): warnings are logged once per assertion and return 0; errors set the
 * message and return -1. (log.c) */
int hlc_assert_failed(hlc_data *d, int32_t k, int level, const char *message, const char *where);

/* sign(x) as in Modelica: -1, 0 or 1. */
static inline hlc_real hlc_sign(hlc_real x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

/* --- nls.c ----------------------------------------------------------------------------------- */
/* Solve A z = b in place (Gaussian elimination with partial pivoting). A is row-major n x n and
 * is destroyed; b holds the solution on return. Returns 0, or k + 1 when column k has no usable
 * pivot (singular or non-finite matrix). */
int hlc_dense_solve(int32_t n, hlc_real *A, hlc_real *b);
/* hlc_dense_solve(1, &a, b), inline: generated code solves hundreds of these per evaluation (an
 * equation whose coefficient of its unknown switches with the mode). */
static inline int hlc_solve1(hlc_real a, hlc_real *b) {
  *b = *b / a; /* a = 0 makes it inf or nan */
  return isfinite(a) && isfinite(*b) ? 0 : 1;
}
/* The same for a system whose matrix depends on discrete values (a mixed system): a singular
 * but consistent one -- two stuck friction elements holding one motion share a torque -- gets
 * its minimum-norm solution, or with flags HLC_SOLVE_BASIC its basic solution (the
 * undetermined unknowns, the last columns, 0). Generated code passes HLC_SPLIT(d). */
int hlc_dense_solve_mixed(int32_t n, hlc_real *A, hlc_real *b, int flags);

/* Doubles of work space hlc_dense_solve_cached needs for an n x n system with nnz structural
 * nonzeros. */
#define HLC_LU_CACHE_WORK(n, nnz) (7 + 5 * (size_t)(n) * (size_t)(n) + 4 * (size_t)(n) + (size_t)(nnz))

/* hlc_dense_solve (flags 0) or hlc_dense_solve_mixed (flags HLC_SOLVE_MIXED) for a matrix that
 * rarely changes (it depends on parameters and discrete values only), given by its structural
 * nonzeros: vals[q] at the row-major position pos[q], every other entry 0 (pos fixed for a
 * cache). The LU factorization is kept in `cache` (HLC_LU_CACHE_WORK(n, nnz) doubles of
 * d->work, zero-initialised) and reused, with only forward and back substitution, while the
 * nnz values are bit-identical to those it was computed from: O(nnz) per call to check, not
 * O(n*n). The result and the return code are bit-identical to the uncached solve.
 * With HLC_SOLVE_ZERO_RHS, b = 0 returns at once (the solution 0; only the sign of a zero may
 * differ) if the cached matrix is regular (or consistent), without comparing it: for Jacobian
 * tangents (most of which do not reach a given system), whose matrix the rhs evaluation just
 * before has solved with. */
enum { HLC_SOLVE_MIXED = 1, HLC_SOLVE_ZERO_RHS = 2, HLC_SOLVE_BASIC = 4, HLC_SOLVE_CURRENT = 8,
       HLC_SOLVE_REGULAR = 16 };
/* With HLC_SOLVE_REGULAR, a matrix that is not regular returns HLC_SOLVE_IRREGULAR with b
 * untouched (also with HLC_SOLVE_ZERO_RHS) instead of its minimum-norm or basic solution: a torn
 * mixed system, whose caller then solves the whole loop (the split of a singular one is over
 * all its unknowns). */
#define HLC_SOLVE_IRREGULAR (-1)
/* The split of singular locked systems the instance uses now (hlc_data.singular_basic). */
#define HLC_SPLIT(d) ((d)->singular_basic ? HLC_SOLVE_BASIC : 0)
int hlc_dense_solve_cached(int32_t n, int32_t nnz, const int32_t *pos, const hlc_real *vals,
                           hlc_real *b, int flags, hlc_real *cache);

/* Event-constant values kept in work memory (the zero crossings' masks, LU caches): the cell
 * `stamp` says in which frozen stretch they were last computed or checked; between events
 * nothing they depend on can change. */
static inline int hlc_stamp_current(const hlc_data *d, const hlc_real *stamp) {
  return d->frozen && *stamp == d->epoch;
}
static inline void hlc_stamp_set(const hlc_data *d, hlc_real *stamp) {
  *stamp = d->frozen ? d->epoch : -1.0;
}
/* Once an LU cache has been checked in the current frozen stretch (hlc_lu_stamp after the
 * solve), generated code neither assembles nor compares the matrix again and passes
 * HLC_SOLVE_CURRENT, which skips the comparison (a fifth of the aircraft's model evaluations
 * went into the assembly alone). Its stamp is cache[5]. */
static inline int hlc_lu_current(const hlc_data *d, const hlc_real *cache) {
  return cache[0] == 1.0 && hlc_stamp_current(d, cache + 5);
}
static inline void hlc_lu_stamp(const hlc_data *d, hlc_real *cache) {
  hlc_stamp_set(d, cache + 5);
}

/* Callback of an equation system: out = F(z) (residuals) or out = dF/dz (row-major n x n) at
 * the iterate z, evaluated with the context e. Returns 0, or the model's error code. */
typedef int (*hlc_system_fn)(hlc_eval *e, const hlc_real *z, hlc_real *out);

/* Doubles of work space hlc_newton_solve needs for n unknowns. */
#define HLC_NEWTON_WORK(n) ((size_t)(n) * (size_t)(n) + 5 * (size_t)(n))

/* Solve F(z) = 0 by damped Newton (backtracking on |F|), starting from z (updated in place).
 * `jac` may be NULL: forward differences then. On success returns 0 and the last call of
 * `res` was at the returned z (so every variable the callback writes is consistent with it).
 * On failure returns 1 (recoverable: the integrator may retry with a smaller step) with a
 * message naming `label` in e->d->message. `work`: HLC_NEWTON_WORK(n) doubles. */
int hlc_newton_solve(hlc_eval *e, const char *label, int32_t n, hlc_real *z, hlc_system_fn res,
                     hlc_system_fn jac, hlc_real *work);

/* --- jacobian.c ------------------------------------------------------------------------------ */
/* A generated function of the model (one segment of the Jacobian's tangent code). */
typedef int (*hlc_part_fn)(hlc_eval *e);

/* Column groups (structurally orthogonal columns of the CSC pattern) for forward-mode Jacobians:
 * the columns of group g are cols[start[g] .. start[g+1]). The tangent code comes in segments:
 * segment s runs for group g iff bit s % 64 of active[g * words + s / 64] is set, words =
 * (n_segments + 63) / 64 (it reads the seed of one of the group's columns); for the other
 * groups all it computes is 0, and the work cells it writes, cells[cell_start[s] ..
 * cell_start[s+1]), must read as 0. */
typedef struct hlc_jac_groups {
  int32_t n_groups;
  const int32_t *start, *cols;
  int32_t n_segments;
  const hlc_part_fn *segments;
  const uint64_t *active;
  const int32_t *cell_start, *cells;
} hlc_jac_groups;

/* Assemble d xdot / d x from directional derivatives: for each group, seed[j] = 1 for the
 * group's columns (0 elsewhere), run the segments it reaches (they write dxdot = J * seed), and
 * scatter the entries into jac (CSC values of the model's pattern when `sparse`, else
 * column-major n x n). A skipped segment that ran for an earlier group has its cells zeroed
 * first: `ran` (n_segments doubles of d->work, zero-initialised like the cells) holds a bit
 * mask of the segments whose cells may hold values. seed and dxdot are n doubles each.
 * Returns 0 or the tangent's error code. */
int hlc_jacobian_forward(hlc_eval *e, const hlc_model *m, const hlc_jac_groups *groups,
                         hlc_real *seed, const hlc_real *dxdot, hlc_real *ran, hlc_real *jac,
                         int sparse);

/* --- sink_memory.c --------------------------------------------------------------------------- */
/* An in-memory result sink (for cffi hosts): every row is time followed by the selected output
 * signals, stored row-major in one growing buffer that stays valid after `end` until
 * hlc_memory_sink_free. `select` holds indices into the hlc_output_refs order (NULL: all). */
int hlc_memory_sink_open(hlc_result_sink *sink, const hlc_model *m, const int32_t *select,
                         int32_t n_select, char *err, size_t errlen);
long hlc_memory_sink_rows(const hlc_result_sink *sink);
int32_t hlc_memory_sink_width(const hlc_result_sink *sink); /* 1 + number of signals */
const hlc_real *hlc_memory_sink_data(const hlc_result_sink *sink);
void hlc_memory_sink_free(hlc_result_sink *sink);

#ifdef __cplusplus
}
#endif
#endif /* HLC_RT_H */
