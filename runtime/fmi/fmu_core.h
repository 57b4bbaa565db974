/*
 * fmu_core.h -- what fmi2.c and fmi3.c share: one FMU instance over an hlc_data, its state
 * machine, value references, getters and setters, co-simulation through the runtime's stepper
 * (hlc_stepper_*) and model exchange through the model's own functions (rhs, zero_crossings,
 * the event iteration). The FMI-version wrappers only translate types and status codes.
 *
 * Value references (the same numbering in hlc/fmu/model_description.py):
 *   0                time (listed in FMI 3 only: the independent variable)
 *   1 ..             the states x, then their derivatives xdot, the reals v, the parameters p
 *                    (top-level inputs are parameters flagged in hlc_fmu_info), the discrete
 *                    values d, then the aliases (each its own reference: negated ones too),
 *                    then the event indicators (zero-crossing functions; variables in FMI 3)
 */
#ifndef HLC_FMU_CORE_H
#define HLC_FMU_CORE_H

#include "hlc_rt.h"

/* Generated per FMU by hlc/fmu (fmu_info.c): what the descriptor does not say. */
typedef struct hlc_fmu_info {
  const char *token;          /* GUID (FMI 2) / instantiationToken (FMI 3) */
  int32_t n_inputs;           /* parameter indices that are top-level inputs */
  const int32_t *inputs;
  int32_t n_constants;        /* parameter indices that are constants (never settable) */
  const int32_t *constants;
} hlc_fmu_info;

const hlc_fmu_info *hlc_fmu_info_entry(void);

/* Status codes (the FMI ones share their order: ok, warning, discard, error, fatal). */
enum { HLC_FMU_OK = 0, HLC_FMU_WARNING = 1, HLC_FMU_DISCARD = 2, HLC_FMU_ERROR = 3,
       HLC_FMU_FATAL = 4 };

/* Instance states (FMI 2 and 3 name them alike). */
enum { FMU_INSTANTIATED, FMU_INIT, FMU_STEP, FMU_EVENT, FMU_CONTINUOUS, FMU_TERMINATED,
       FMU_ERROR };

/* What a value reference refers to. */
enum { VR_TIME, VR_STATE, VR_DER, VR_REAL, VR_PARAM, VR_DISCRETE, VR_INDICATOR };

typedef struct hlc_fmu hlc_fmu;
/* The wrapper's logger: status (HLC_FMU_*), category, the finished message (not a format). */
typedef void (*hlc_fmu_logger)(hlc_fmu *f, int status, const char *category, const char *msg);

struct hlc_fmu {
  const hlc_model *m;
  const hlc_fmu_info *info;
  hlc_data *d;
  char *name;                  /* instance name */
  int cs;                      /* 1: co-simulation, 0: model exchange */
  int state;
  int logging;                 /* debug logging on (errors and warnings are always logged) */
  hlc_fmu_logger log;
  void *env;                   /* the wrapper's callbacks and environment */
  /* experiment */
  hlc_real start, stop, tolerance;
  int stop_defined, tolerance_defined;
  /* initialization */
  int initialized;             /* the model was initialized at `start` (lazy in init mode) */
  /* co-simulation */
  hlc_stepper *stepper;
  hlc_sim_stats stats;
  int inputs_changed;          /* an input was set since the last step: restart first */
  hlc_real last_time;          /* last successful communication point */
  int terminated;              /* the model called terminate() */
  /* model exchange */
  int outputs_valid;           /* d->v, d->xdot are consistent with d->t, d->x */
  hlc_real next_event;         /* the time event announced by the last event update */
  int first_event;             /* the event mode right after initialization: already iterated */
  hlc_real *left;              /* x and v before the current event: pre() of continuous vars */
  long event_passes;
  char *is_input, *is_constant;/* [n_params] */
  char *params_file;           /* resources/parameters.json, or NULL */
  int32_t n_vr;                /* value references 0 .. n_vr-1 */
};

/* Instantiation; NULL (with a logged message through `log`) on failure. `resources`: the
 * FMU's resources folder (a path, may be NULL); if it holds parameters.json (a flat JSON
 * object as for the executable's --params, written by hlc for a campaign's test case), those
 * values replace the parameter defaults, also after a reset. */
hlc_fmu *hlc_fmu_new(const char *name, const char *token, int cs, int logging,
                     hlc_fmu_logger log, void *env, const char *resources);
/* The path of a file:// URI (FMI 2 resource locations), percent-decoded, into out; 0 or -1. */
int hlc_fmu_uri_path(const char *uri, char *out, size_t len);
void hlc_fmu_free(hlc_fmu *f);
int hlc_fmu_reset(hlc_fmu *f);

/* Logging: error/warning always, others only with debug logging on. */
void hlc_fmu_logf(hlc_fmu *f, int status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Log an error and return HLC_FMU_ERROR (`state`: the calling function's name). */
int hlc_fmu_error(hlc_fmu *f, const char *func, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* HLC_FMU_OK if the instance is in one of the states (bit mask 1 << FMU_*), else a logged
 * error naming the function and the state. */
int hlc_fmu_allowed(hlc_fmu *f, const char *func, unsigned states);

int hlc_fmu_setup(hlc_fmu *f, int tol_defined, hlc_real tol, hlc_real start, int stop_defined,
                  hlc_real stop);
int hlc_fmu_enter_init(hlc_fmu *f);
int hlc_fmu_exit_init(hlc_fmu *f);
int hlc_fmu_terminate(hlc_fmu *f);

/* Values: `type` is the FMI base type asked for (HLC_TYPE_REAL/INTEGER/BOOLEAN). */
int hlc_fmu_get(hlc_fmu *f, const char *func, int type, const uint32_t *vr, size_t n,
                double *out);
int hlc_fmu_set(hlc_fmu *f, const char *func, int type, const uint32_t *vr, size_t n,
                const double *in);

/* Co-simulation */
int hlc_fmu_do_step(hlc_fmu *f, hlc_real t, hlc_real h);

/* Model exchange */
int hlc_fmu_set_time(hlc_fmu *f, hlc_real t);
int hlc_fmu_set_states(hlc_fmu *f, const double *x, size_t n);
int hlc_fmu_get_states(hlc_fmu *f, double *x, size_t n);
int hlc_fmu_get_derivatives(hlc_fmu *f, double *dx, size_t n);
int hlc_fmu_get_nominals(hlc_fmu *f, double *nom, size_t n);
int hlc_fmu_get_indicators(hlc_fmu *f, double *g, size_t n);
int hlc_fmu_enter_event_mode(hlc_fmu *f);
/* One event update: runs the event iteration to its end. */
int hlc_fmu_update_discrete(hlc_fmu *f, int *states_changed, int *terminate,
                            int *next_defined, hlc_real *next_time);
int hlc_fmu_enter_continuous(hlc_fmu *f);
/* An accepted integrator step: the model's assertions at the current values. */
int hlc_fmu_completed_step(hlc_fmu *f, const char *func);

#endif /* HLC_FMU_CORE_H */
