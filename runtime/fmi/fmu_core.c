/*
 * fmu_core.c -- one FMU instance over an hlc_data (see fmu_core.h): the state machine, value
 * references, checked getters and setters, initialization, co-simulation through the stepper
 * and model exchange through the model's functions. Every refused call logs why and returns
 * HLC_FMU_ERROR; nothing here aborts or reads past a caller's array bounds it was told.
 */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_core.h"

static const char *const STATE_NAMES[] = {"instantiated", "initialization mode",
                                          "step mode", "event mode", "continuous-time mode",
                                          "terminated", "error"};

/* ------------------------------------------------------------------------------------------ */
/* logging                                                                                     */
/* ------------------------------------------------------------------------------------------ */

static void vlog(hlc_fmu *f, int status, const char *category, const char *fmt, va_list ap) {
  if (!f->log || (status == HLC_FMU_OK && !f->logging)) return;
  char buf[2048];
  vsnprintf(buf, sizeof buf, fmt, ap);
  f->log(f, status, category, buf);
}

void hlc_fmu_logf(hlc_fmu *f, int status, const char *category, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog(f, status, category, fmt, ap);
  va_end(ap);
}

int hlc_fmu_error(hlc_fmu *f, const char *func, const char *fmt, ...) {
  char buf[1800];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  hlc_fmu_logf(f, HLC_FMU_ERROR, "logStatusError", "%s: %s", func, buf);
  return HLC_FMU_ERROR;
}

int hlc_fmu_allowed(hlc_fmu *f, const char *func, unsigned states) {
  if (!f->d) return hlc_fmu_error(f, func, "the instance is unusable after a failed reset");
  if (states & (1u << f->state)) return HLC_FMU_OK;
  return hlc_fmu_error(f, func, "not allowed in %s", STATE_NAMES[f->state]);
}

/* A failure of the model or the solver: the instance goes to the error state. */
static int failed(hlc_fmu *f, const char *func, const char *what) {
  f->state = FMU_ERROR;
  return hlc_fmu_error(f, func, "%s", what[0] ? what : "the model failed (no message)");
}

/* Messages of the runtime (d->log): warnings and errors always, the rest with logging on. */
static void runtime_log(void *user, int level, const char *message) {
  hlc_fmu *f = user;
  if (level == HLC_LOG_ERROR) hlc_fmu_logf(f, HLC_FMU_ERROR, "logStatusError", "%s", message);
  else if (level == HLC_LOG_WARNING)
    hlc_fmu_logf(f, HLC_FMU_WARNING, "logStatusWarning", "%s", message);
  else hlc_fmu_logf(f, HLC_FMU_OK, "logAll", "%s", message);
}

/* ------------------------------------------------------------------------------------------ */
/* instances                                                                                   */
/* ------------------------------------------------------------------------------------------ */

/* A fresh hlc_data with the defaults (and the case's parameters.json); -1: out of memory,
 * -2: a bad parameter file (logged). */
static int new_data(hlc_fmu *f) {
  f->d = hlc_data_new(f->m);
  if (!f->d) return -1;
  if (f->params_file) {
    char err[1024];
    if (hlc_params_load_json(f->d, f->params_file, err, sizeof err) != HLC_OK) {
      hlc_fmu_error(f, "instantiate", "%s", err);
      return -2;
    }
  }
  f->d->user = f;
  f->d->log = runtime_log;
  f->d->left_x = f->left;
  f->d->left_v = f->left + f->m->n_states;
  f->state = FMU_INSTANTIATED;
  f->initialized = f->inputs_changed = f->terminated = f->outputs_valid = 0;
  f->stepper = NULL;
  f->start = f->m->experiment.start_time;
  f->stop = f->m->experiment.stop_time;
  f->tolerance = f->m->experiment.tolerance;
  f->stop_defined = f->tolerance_defined = 0;
  f->last_time = f->start;
  return 0;
}

int hlc_fmu_uri_path(const char *uri, char *out, size_t len) {
  const char *p = uri;
  if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
  else if (strncmp(p, "file:///", 8) == 0) p += 7;
  else if (strncmp(p, "file:/", 6) == 0) p += 5;
  else return -1;
  size_t n = 0;
  for (; *p; p++) {
    int c = (unsigned char)*p;
    if (c == '%' && isxdigit((unsigned char)p[1]) && isxdigit((unsigned char)p[2])) {
      char hex[3] = {p[1], p[2], 0};
      c = (int)strtol(hex, NULL, 16);
      p += 2;
    }
    if (n + 1 >= len) return -1;
    out[n++] = (char)c;
  }
  out[n] = '\0';
  return 0;
}

/* resources/parameters.json if it exists (malloc'ed path), else NULL. */
static char *params_file(const char *resources) {
  if (!resources || !resources[0]) return NULL;
  size_t n = strlen(resources);
  char *path = malloc(n + 32);
  if (!path) return NULL;
  snprintf(path, n + 32, "%s%sparameters.json", resources,
           resources[n - 1] == '/' ? "" : "/");
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    free(path);
    return NULL;
  }
  fclose(fp);
  return path;
}

hlc_fmu *hlc_fmu_new(const char *name, const char *token, int cs, int logging,
                     hlc_fmu_logger log, void *env, const char *resources) {
  hlc_fmu tmp;
  memset(&tmp, 0, sizeof tmp);
  tmp.log = log;
  tmp.env = env;
  tmp.logging = logging;
  tmp.name = (char *)(name ? name : "?");
  const hlc_model *m = hlc_model_entry();
  const hlc_fmu_info *info = hlc_fmu_info_entry();
  char err[512];
  if (!name || !name[0]) {
    hlc_fmu_error(&tmp, "instantiate", "the instance name is empty");
    return NULL;
  }
  if (!token || strcmp(token, info->token) != 0) {
    hlc_fmu_error(&tmp, "instantiate", "the GUID/instantiation token \"%s\" is not this FMU's "
                  "(\"%s\"): the modelDescription.xml does not belong to this binary",
                  token ? token : "(null)", info->token);
    return NULL;
  }
  if (hlc_model_validate(m, err, sizeof err) != HLC_OK) {
    hlc_fmu_error(&tmp, "instantiate", "%s", err);
    return NULL;
  }
  hlc_fmu *f = calloc(1, sizeof *f);
  if (!f) return NULL;
  *f = tmp;
  f->m = m;
  f->info = info;
  f->cs = cs;
  f->name = malloc(strlen(name) + 1);
  f->left = calloc((size_t)m->n_states + (size_t)m->n_reals + 1, sizeof(hlc_real));
  f->is_input = calloc((size_t)m->n_params + 1, 1);
  f->is_constant = calloc((size_t)m->n_params + 1, 1);
  f->params_file = params_file(resources);
  int rc = -1;
  if (!f->name || !f->left || !f->is_input || !f->is_constant || (rc = new_data(f)) != 0) {
    if (rc == -1) hlc_fmu_error(&tmp, "instantiate", "out of memory");
    hlc_fmu_free(f);
    return NULL;
  }
  strcpy(f->name, name);
  for (int32_t k = 0; k < info->n_inputs; k++)
    if (info->inputs[k] >= 0 && info->inputs[k] < m->n_params) f->is_input[info->inputs[k]] = 1;
  for (int32_t k = 0; k < info->n_constants; k++)
    if (info->constants[k] >= 0 && info->constants[k] < m->n_params)
      f->is_constant[info->constants[k]] = 1;
  f->n_vr = 1 + 2 * m->n_states + m->n_reals + m->n_params + m->n_discrete + m->n_aliases +
            m->n_zero_crossings;
  if (logging) hlc_log_set_level(HLC_LOG_INFO);
  return f;
}

void hlc_fmu_free(hlc_fmu *f) {
  if (!f) return;
  if (f->stepper) hlc_stepper_end(f->stepper, 0);
  if (f->d) hlc_data_free(f->d);
  free(f->left);
  free(f->is_input);
  free(f->is_constant);
  free(f->params_file);
  free(f->name);
  free(f);
}

int hlc_fmu_reset(hlc_fmu *f) {
  if (f->stepper) hlc_stepper_end(f->stepper, 0);
  f->stepper = NULL;
  hlc_data_free(f->d);
  int rc = new_data(f);
  if (rc != 0) {
    if (f->d) hlc_data_free(f->d);
    f->d = NULL;
    f->state = FMU_ERROR;
    return rc == -1 ? hlc_fmu_error(f, "reset", "out of memory") : HLC_FMU_ERROR;
  }
  return HLC_FMU_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* initialization                                                                              */
/* ------------------------------------------------------------------------------------------ */

int hlc_fmu_setup(hlc_fmu *f, int tol_defined, hlc_real tol, hlc_real start, int stop_defined,
                  hlc_real stop) {
  if (!isfinite(start) || (stop_defined && !(stop > start)) ||
      (tol_defined && !(tol > 0 && tol < 1)))
    return hlc_fmu_error(f, "setup experiment", "bad experiment: start %g, stop %g (%s), "
                         "tolerance %g (%s)", start, stop, stop_defined ? "defined" : "undefined",
                         tol, tol_defined ? "defined" : "undefined");
  f->start = start;
  f->last_time = start;
  f->stop_defined = stop_defined;
  f->stop = stop_defined ? stop : 1e300;
  f->tolerance_defined = tol_defined;
  if (tol_defined) f->tolerance = tol;
  return HLC_FMU_OK;
}

int hlc_fmu_enter_init(hlc_fmu *f) {
  if (!f->stop_defined) f->stop = 1e300;
  f->state = FMU_INIT;
  f->initialized = 0;
  return HLC_FMU_OK;
}

/* Model exchange: initialize() at t = start, the initial event iteration, the outputs. */
static int init_model(hlc_fmu *f, char *msg, size_t len) {
  hlc_data *d = f->d;
  const hlc_model *m = f->m;
  d->t = f->start;
  d->message[0] = '\0';
  if (m->initialize(d) != 0) {
    snprintf(msg, len, "initialization failed at t = %g: %s", f->start,
             d->message[0] ? d->message : "(no message from the model)");
    return -1;
  }
  if (m->event_update) {
    memcpy(f->left, d->x, sizeof(hlc_real) * (size_t)m->n_states);
    memcpy(f->left + m->n_states, d->v, sizeof(hlc_real) * (size_t)m->n_reals);
    memcpy(d->pre_d, d->d, sizeof(hlc_real) * (size_t)m->n_discrete);
    memset(d->rel, 0, sizeof(hlc_real) * (size_t)m->n_relations);
    d->initial = 1;
    d->sampling = 1;
    if (hlc_event_iteration(d, f->start, 100, msg, len, &f->event_passes) != HLC_OK) return -1;
  }
  int rc = m->outputs ? m->outputs(d, d->t, d->x, d->xdot)
                      : (m->rhs ? m->rhs(d, d->t, d->x, d->xdot) : 0);
  if (rc == 0 && m->check) rc = m->check(d, d->t);
  if (rc != 0) {
    snprintf(msg, len, "evaluating the model at t = %g failed: %s", f->start,
             d->message[0] ? d->message : "(no message from the model)");
    return -1;
  }
  f->outputs_valid = 1;
  return 0;
}

/* Initialize now if not done yet for the current parameters (lazy in initialization mode, so
 * that values can be read there). */
static int ensure_initialized(hlc_fmu *f, const char *func) {
  if (f->initialized) return HLC_FMU_OK;
  if (f->cs) {
    hlc_sim_options opt;
    hlc_sim_options_default(f->m, &opt);
    opt.run.start_time = f->start;
    opt.run.stop_time = f->stop;
    opt.run.interval = 1.0; /* unused by the stepper */
    opt.run.tolerance = f->tolerance;
    f->d->t = f->start;
    int rc = hlc_stepper_begin(f->d, &opt, &f->stepper, &f->stats);
    if (rc != HLC_OK) { /* (while it runs, the stepper keeps the left limits itself) */
      f->d->left_x = f->left;
      f->d->left_v = f->left + f->m->n_states;
      return failed(f, func, f->stats.message);
    }
  } else {
    char msg[1400];
    if (init_model(f, msg, sizeof msg) != 0) return failed(f, func, msg);
  }
  f->initialized = 1;
  f->last_time = f->start;
  return HLC_FMU_OK;
}

int hlc_fmu_exit_init(hlc_fmu *f) {
  int rc = ensure_initialized(f, "exit initialization mode");
  if (rc != HLC_FMU_OK) return rc;
  f->inputs_changed = 0;
  if (f->cs) {
    f->state = FMU_STEP;
  } else {
    f->state = FMU_EVENT;
    f->first_event = 1;
  }
  hlc_fmu_logf(f, HLC_FMU_OK, "logAll", "initialized at t = %g", f->start);
  return HLC_FMU_OK;
}

int hlc_fmu_terminate(hlc_fmu *f) {
  int rc = HLC_FMU_OK;
  if (f->cs && f->stepper) {
    if (hlc_stepper_end(f->stepper, !f->terminated) != HLC_OK) rc = HLC_FMU_ERROR;
    f->stepper = NULL;
    f->d->left_x = f->left;
    f->d->left_v = f->left + f->m->n_states;
  } else if (!f->cs && f->m->event_update && f->initialized) {
    char msg[1400];
    f->d->terminal = 1;
    if (hlc_event_iteration(f->d, f->d->t, 100, msg, sizeof msg, &f->event_passes) != HLC_OK) {
      hlc_fmu_error(f, "terminate", "%s", msg);
      rc = HLC_FMU_ERROR;
    }
    f->outputs_valid = 0;
  }
  if (rc != HLC_FMU_OK) {
    if (f->cs) hlc_fmu_error(f, "terminate", "%s", f->stats.message);
    f->state = FMU_ERROR;
    return rc;
  }
  f->state = FMU_TERMINATED;
  return HLC_FMU_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* value references                                                                            */
/* ------------------------------------------------------------------------------------------ */

typedef struct ref {
  int kind;                   /* VR_* of the storage (an alias resolved to its target) */
  int32_t index;
  int negate;
  int type;                   /* HLC_TYPE_* of the variable */
  int alias;                  /* from the alias table (read-only) */
  const hlc_var_info *info;   /* NULL for time */
} ref;

static int decode(const hlc_fmu *f, uint32_t vr, ref *r) {
  const hlc_model *m = f->m;
  memset(r, 0, sizeof *r);
  r->type = HLC_TYPE_REAL;
  if (vr >= (uint32_t)f->n_vr) return -1;
  int64_t k = vr;
  if (k == 0) { r->kind = VR_TIME; return 0; }
  k -= 1;
  if (k < m->n_states) { r->kind = VR_STATE; r->index = (int32_t)k; r->info = &m->states[k]; return 0; }
  k -= m->n_states;
  if (k < m->n_states) {
    r->kind = VR_DER; r->index = (int32_t)k;
    r->info = m->derivatives ? &m->derivatives[k] : NULL;
    return 0;
  }
  k -= m->n_states;
  if (k < m->n_reals) { r->kind = VR_REAL; r->index = (int32_t)k; r->info = &m->reals[k]; return 0; }
  k -= m->n_reals;
  if (k < m->n_params) {
    r->kind = VR_PARAM; r->index = (int32_t)k; r->info = &m->params[k];
    r->type = r->info->type;
    return 0;
  }
  k -= m->n_params;
  if (k < m->n_discrete) {
    r->kind = VR_DISCRETE; r->index = (int32_t)k; r->info = &m->discrete[k];
    r->type = r->info->type;
    return 0;
  }
  k -= m->n_discrete;
  if (k >= m->n_aliases) {
    r->kind = VR_INDICATOR;
    r->index = (int32_t)(k - m->n_aliases);
    return 0;
  }
  const hlc_alias *a = &m->aliases[k];
  static const int KINDS[] = {VR_TIME, VR_STATE, VR_DER, VR_REAL, VR_DISCRETE, VR_PARAM};
  if (a->kind < 0 || a->kind > HLC_KIND_PARAM) return -1;
  r->kind = KINDS[a->kind];
  r->index = a->index;
  r->negate = a->negate;
  r->alias = 1;
  r->info = &a->info;
  r->type = a->info.type;
  return 0;
}

static const char *vr_name(const ref *r) {
  if (r->kind == VR_INDICATOR) return "an event indicator";
  return r->kind == VR_TIME ? "time" : (r->info ? r->info->name : "a derivative");
}

static const char *const TYPE_NAMES[] = {"a Real", "an Integer", "a Boolean"};

static double raw_value(const hlc_fmu *f, const ref *r) {
  const hlc_data *d = f->d;
  double v;
  switch (r->kind) {
  case VR_TIME: v = d->t; break;
  case VR_STATE: v = d->x[r->index]; break;
  case VR_DER: v = d->xdot[r->index]; break;
  case VR_REAL: v = d->v[r->index]; break;
  case VR_PARAM: v = d->p[r->index]; break;
  case VR_INDICATOR: v = d->g[r->index]; break;
  default: v = d->d[r->index]; break;
  }
  return r->negate ? -v : v;
}

/* Model exchange: the reals and derivatives for the current (t, x) and inputs. */
static int ensure_outputs(hlc_fmu *f, const char *func) {
  if (f->cs || f->outputs_valid || !f->initialized) return HLC_FMU_OK;
  hlc_data *d = f->d;
  const hlc_model *m = f->m;
  d->message[0] = '\0';
  int rc = m->outputs ? m->outputs(d, d->t, d->x, d->xdot)
                      : (m->rhs ? m->rhs(d, d->t, d->x, d->xdot) : 0);
  if (rc < 0) return failed(f, func, d->message);
  if (rc > 0) { /* recoverable: the importer may retry with another step */
    hlc_fmu_logf(f, HLC_FMU_DISCARD, "logStatusWarning", "%s: %s", func, d->message);
    return HLC_FMU_DISCARD;
  }
  f->outputs_valid = 1;
  return HLC_FMU_OK;
}

#define ANY_BUT_INSTANTIATED_TERMINATED_ERROR                                                 \
  ((1u << FMU_INSTANTIATED) | (1u << FMU_INIT) | (1u << FMU_STEP) | (1u << FMU_EVENT) |       \
   (1u << FMU_CONTINUOUS))
#define ANY_BUT_INSTANTIATED                                                                  \
  ((1u << FMU_INIT) | (1u << FMU_STEP) | (1u << FMU_EVENT) | (1u << FMU_CONTINUOUS) |         \
   (1u << FMU_TERMINATED) | (1u << FMU_ERROR))

int hlc_fmu_get(hlc_fmu *f, const char *func, int type, const uint32_t *vr, size_t n,
                double *out) {
  int rc = hlc_fmu_allowed(f, func, ANY_BUT_INSTANTIATED);
  if (rc != HLC_FMU_OK) return rc;
  if (n > 0 && (!vr || !out)) return hlc_fmu_error(f, func, "NULL array for %zu values", n);
  ref r;
  for (size_t i = 0; i < n; i++) { /* check every reference before computing anything */
    if (decode(f, vr[i], &r) != 0)
      return hlc_fmu_error(f, func, "value reference %u does not exist (0 .. %d)", vr[i],
                           (int)f->n_vr - 1);
    if (r.type != type)
      return hlc_fmu_error(f, func, "value reference %u (%s) is %s, not %s", vr[i],
                           vr_name(&r), TYPE_NAMES[r.type], TYPE_NAMES[type]);
  }
  if (f->state == FMU_INIT && (rc = ensure_initialized(f, func)) != HLC_FMU_OK) return rc;
  if (f->state != FMU_ERROR && (rc = ensure_outputs(f, func)) != HLC_FMU_OK) return rc;
  int indicators = 0;
  for (size_t i = 0; i < n; i++) {
    decode(f, vr[i], &r);
    if (r.kind == VR_INDICATOR && !indicators++ && f->state != FMU_ERROR &&
        f->m->zero_crossings(f->d, f->d->t, f->d->x, f->d->g) < 0)
      return failed(f, func, f->d->message);
    out[i] = raw_value(f, &r);
  }
  return HLC_FMU_OK;
}

int hlc_fmu_set(hlc_fmu *f, const char *func, int type, const uint32_t *vr, size_t n,
                const double *in) {
  int rc0 = hlc_fmu_allowed(f, func, ANY_BUT_INSTANTIATED_TERMINATED_ERROR);
  if (rc0 != HLC_FMU_OK) return rc0;
  if (n > 0 && (!vr || !in)) return hlc_fmu_error(f, func, "NULL array for %zu values", n);
  ref r;
  for (size_t i = 0; i < n; i++) { /* all or nothing */
    if (decode(f, vr[i], &r) != 0)
      return hlc_fmu_error(f, func, "value reference %u does not exist (0 .. %d)", vr[i],
                           (int)f->n_vr - 1);
    const char *name = vr_name(&r);
    if (r.type != type)
      return hlc_fmu_error(f, func, "value reference %u (%s) is %s, not %s", vr[i], name,
                           TYPE_NAMES[r.type], TYPE_NAMES[type]);
    if (r.alias)
      return hlc_fmu_error(f, func, "%s (value reference %u) is an alias and cannot be set",
                           name, vr[i]);
    if (r.kind != VR_PARAM)
      return hlc_fmu_error(f, func, "%s (value reference %u) is computed by the model and "
                           "cannot be set", name, vr[i]);
    if (f->is_constant[r.index])
      return hlc_fmu_error(f, func, "%s (value reference %u) is a constant", name, vr[i]);
    if (f->m->params[r.index].flags & HLC_PARAM_DEPENDENT)
      return hlc_fmu_error(f, func, "%s (value reference %u) is a calculated parameter",
                           name, vr[i]);
    if (!f->is_input[r.index] && f->state != FMU_INSTANTIATED && f->state != FMU_INIT)
      return hlc_fmu_error(f, func, "parameter %s (value reference %u) can only be set before "
                           "the end of initialization (now: %s)", name, vr[i],
                           STATE_NAMES[f->state]);
    double v = in[i];
    if (!isfinite(v) || (type == HLC_TYPE_INTEGER && v != floor(v)) ||
        (type == HLC_TYPE_BOOLEAN && v != 0.0 && v != 1.0))
      return hlc_fmu_error(f, func, "bad value %g for %s", v, name);
  }
  for (size_t i = 0; i < n; i++) {
    decode(f, vr[i], &r);
    double v = r.negate ? -in[i] : in[i];
    if (f->d->p[r.index] == v) continue;
    f->d->p[r.index] = v;
    if (f->state == FMU_INIT && f->initialized) { /* initialize again with the new value */
      if (f->stepper) hlc_stepper_end(f->stepper, 0);
      f->stepper = NULL;
      f->d->left_x = f->left;
      f->d->left_v = f->left + f->m->n_states;
      f->initialized = 0;
    }
    f->inputs_changed = 1;
    f->outputs_valid = 0;
  }
  return HLC_FMU_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* co-simulation                                                                               */
/* ------------------------------------------------------------------------------------------ */

int hlc_fmu_do_step(hlc_fmu *f, hlc_real t, hlc_real h) {
  static const char *func = "do step";
  int rc = hlc_fmu_allowed(f, func, 1u << FMU_STEP);
  if (rc != HLC_FMU_OK) return rc;
  hlc_real now = hlc_stepper_time(f->stepper);
  if (!isfinite(t) || !isfinite(h) || h < 0)
    return hlc_fmu_error(f, func, "bad communication point %g or step size %g", t, h);
  if (fabs(t - now) > 1e-9 * fmax(1.0, fabs(now)))
    return hlc_fmu_error(f, func, "the communication point %.17g is not the FMU's time "
                         "%.17g (steps cannot be repeated or skipped)", t, now);
  if (f->stop_defined && t + h > f->stop + 1e-9 * fmax(1.0, fabs(f->stop)))
    return hlc_fmu_error(f, func, "a step to %.17g goes beyond the stop time %.17g", t + h,
                         f->stop);
  if (f->terminated) {
    hlc_fmu_logf(f, HLC_FMU_DISCARD, "logStatusWarning", "%s: the model terminated at t = %g",
                 func, f->last_time);
    return HLC_FMU_DISCARD;
  }
  if (h == 0) return HLC_FMU_OK;
  if (f->inputs_changed) {
    f->inputs_changed = 0;
    if (hlc_stepper_restart(f->stepper) != HLC_OK) return failed(f, func, f->stats.message);
  }
  hlc_real to = t + h;
  if (to > f->stop) to = f->stop;
  if (hlc_stepper_step_to(f->stepper, to) != HLC_OK) return failed(f, func, f->stats.message);
  f->last_time = hlc_stepper_time(f->stepper);
  if (f->stats.terminated) {
    f->terminated = 1;
    hlc_fmu_logf(f, HLC_FMU_DISCARD, "logEvents", "%s", f->stats.message);
    return HLC_FMU_DISCARD;
  }
  return HLC_FMU_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* model exchange                                                                              */
/* ------------------------------------------------------------------------------------------ */

#define ME_MODES ((1u << FMU_EVENT) | (1u << FMU_CONTINUOUS))

int hlc_fmu_set_time(hlc_fmu *f, hlc_real t) {
  int rc = hlc_fmu_allowed(f, "set time", ME_MODES);
  if (rc != HLC_FMU_OK) return rc;
  if (!isfinite(t)) return hlc_fmu_error(f, "set time", "time %g is not finite", t);
  f->d->t = t;
  f->outputs_valid = 0;
  return HLC_FMU_OK;
}

static int check_count(hlc_fmu *f, const char *func, size_t n, int32_t want, const void *p) {
  if (n != (size_t)want)
    return hlc_fmu_error(f, func, "%zu values given, the model has %d", n, (int)want);
  if (n > 0 && !p) return hlc_fmu_error(f, func, "NULL array");
  return HLC_FMU_OK;
}

int hlc_fmu_set_states(hlc_fmu *f, const double *x, size_t n) {
  static const char *func = "set continuous states";
  int rc = hlc_fmu_allowed(f, func, ME_MODES);
  if (rc == HLC_FMU_OK) rc = check_count(f, func, n, f->m->n_states, x);
  if (rc != HLC_FMU_OK) return rc;
  memcpy(f->d->x, x, sizeof(double) * n);
  f->outputs_valid = 0;
  return HLC_FMU_OK;
}

int hlc_fmu_get_states(hlc_fmu *f, double *x, size_t n) {
  static const char *func = "get continuous states";
  int rc = hlc_fmu_allowed(f, func, ANY_BUT_INSTANTIATED & ~(1u << FMU_INIT));
  if (rc == HLC_FMU_OK) rc = check_count(f, func, n, f->m->n_states, x);
  if (rc != HLC_FMU_OK) return rc;
  memcpy(x, f->d->x, sizeof(double) * n);
  return HLC_FMU_OK;
}

int hlc_fmu_get_derivatives(hlc_fmu *f, double *dx, size_t n) {
  static const char *func = "get derivatives";
  int rc = hlc_fmu_allowed(f, func, ANY_BUT_INSTANTIATED & ~(1u << FMU_INIT));
  if (rc == HLC_FMU_OK) rc = check_count(f, func, n, f->m->n_states, dx);
  if (rc == HLC_FMU_OK && f->state != FMU_ERROR) rc = ensure_outputs(f, func);
  if (rc != HLC_FMU_OK) return rc;
  memcpy(dx, f->d->xdot, sizeof(double) * n);
  return HLC_FMU_OK;
}

int hlc_fmu_get_nominals(hlc_fmu *f, double *nom, size_t n) {
  static const char *func = "get nominals of continuous states";
  int rc = check_count(f, func, n, f->m->n_states, nom);
  if (rc != HLC_FMU_OK) return rc;
  for (size_t i = 0; i < n; i++) {
    double v = f->m->state_nominal ? fabs(f->m->state_nominal[i]) : 1.0;
    nom[i] = v > 0 && isfinite(v) ? v : 1.0;
  }
  return HLC_FMU_OK;
}

int hlc_fmu_get_indicators(hlc_fmu *f, double *g, size_t n) {
  static const char *func = "get event indicators";
  int rc = hlc_fmu_allowed(f, func, ANY_BUT_INSTANTIATED & ~(1u << FMU_INIT));
  if (rc == HLC_FMU_OK) rc = check_count(f, func, n, f->m->n_zero_crossings, g);
  if (rc != HLC_FMU_OK || n == 0) return rc;
  hlc_data *d = f->d;
  d->message[0] = '\0';
  if (f->m->zero_crossings(d, d->t, d->x, g) < 0) return failed(f, func, d->message);
  return HLC_FMU_OK;
}

int hlc_fmu_enter_event_mode(hlc_fmu *f) {
  static const char *func = "enter event mode";
  int rc = hlc_fmu_allowed(f, func, ME_MODES);
  if (rc == HLC_FMU_OK) rc = ensure_outputs(f, func);
  if (rc != HLC_FMU_OK) return rc;
  /* the left limits: pre() of continuous variables during the event */
  memcpy(f->left, f->d->x, sizeof(hlc_real) * (size_t)f->m->n_states);
  memcpy(f->left + f->m->n_states, f->d->v, sizeof(hlc_real) * (size_t)f->m->n_reals);
  f->state = FMU_EVENT;
  f->first_event = 0;
  return HLC_FMU_OK;
}

static hlc_real next_time_event(hlc_fmu *f) {
  if (!f->m->next_time_event) return HUGE_VAL;
  f->d->next_time_event = HUGE_VAL;
  f->m->next_time_event(f->d, f->d->t);
  return f->d->next_time_event;
}

int hlc_fmu_update_discrete(hlc_fmu *f, int *states_changed, int *terminate,
                            int *next_defined, hlc_real *next_time) {
  static const char *func = "update discrete states";
  int rc = hlc_fmu_allowed(f, func, 1u << FMU_EVENT);
  if (rc != HLC_FMU_OK) return rc;
  hlc_data *d = f->d;
  const hlc_model *m = f->m;
  *states_changed = 0;
  *terminate = 0;
  if (m->event_update && !f->first_event) {
    char msg[1400];
    hlc_real t = d->t;
    /* a time event: the scheduled one is due (sample() true during this iteration) */
    d->sampling = isfinite(f->next_event) &&
                  fabs(t - f->next_event) <= HLC_TIME_EPS(f->next_event);
    if (hlc_event_iteration(d, t, 100, msg, sizeof msg, &f->event_passes) != HLC_OK)
      return failed(f, func, msg);
    *states_changed = memcmp(d->x, f->left, sizeof(hlc_real) * (size_t)m->n_states) != 0;
    f->outputs_valid = 0;
    if ((rc = ensure_outputs(f, func)) != HLC_FMU_OK) return rc;
    if (m->check && m->check(d, t) != 0) return failed(f, func, d->message);
    if (d->terminate) {
      *terminate = 1;
      hlc_fmu_logf(f, HLC_FMU_OK, "logEvents", "terminate() at t = %g: %s", t,
                   d->terminate_message);
    }
    hlc_fmu_logf(f, HLC_FMU_OK, "logEvents", "event at t = %.12g", t);
  }
  f->first_event = 0;
  hlc_real next = next_time_event(f);
  f->next_event = next;
  *next_defined = isfinite(next);
  *next_time = *next_defined ? next : 0.0;
  return HLC_FMU_OK;
}

int hlc_fmu_completed_step(hlc_fmu *f, const char *func) {
  int rc = hlc_fmu_allowed(f, func, 1u << FMU_CONTINUOUS);
  if (rc == HLC_FMU_OK) rc = ensure_outputs(f, func);
  if (rc != HLC_FMU_OK) return rc;
  f->d->message[0] = '\0';
  if (f->m->check && f->m->check(f->d, f->d->t) != 0) /* assert(): warnings are logged */
    return failed(f, func, f->d->message);
  return HLC_FMU_OK;
}

int hlc_fmu_enter_continuous(hlc_fmu *f) {
  int rc = hlc_fmu_allowed(f, "enter continuous-time mode", 1u << FMU_EVENT);
  if (rc != HLC_FMU_OK) return rc;
  f->state = FMU_CONTINUOUS;
  return HLC_FMU_OK;
}
