/*
 * fmi2.c -- the FMI 2.0 API (co-simulation and model exchange) over fmu_core.c. Only type and
 * status translation lives here; every check, the state machine and the numerics are in the
 * core. FMU states, directional derivatives, input derivatives and strings are not supported
 * (canGetAndSetFMUstate etc. are false in modelDescription.xml) and return fmi2Error.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_core.h"

typedef struct env2 {
  fmi2CallbackFunctions cb;
} env2;

static const fmi2Status STATUS[] = {fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal};

static fmi2Status st(int rc) { return rc >= 0 && rc <= HLC_FMU_FATAL ? STATUS[rc] : fmi2Error; }

static void logger2(hlc_fmu *f, int status, const char *category, const char *msg) {
  env2 *e = f->env;
  if (e && e->cb.logger) /* the message goes as an argument: never as a format */
    e->cb.logger(e->cb.componentEnvironment, f->name, st(status), category, "%s", msg);
}

#define INSTANCE(c) hlc_fmu *f = (hlc_fmu *)(c); if (!f) return fmi2Error

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static const char *const CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusError",
                                         "logAll"};

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
  INSTANCE(c);
  for (size_t i = 0; i < n; i++) {
    int known = 0;
    for (size_t k = 0; k < sizeof CATEGORIES / sizeof CATEGORIES[0]; k++)
      if (categories && categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) known = 1;
    if (!known)
      return st(hlc_fmu_error(f, "fmi2SetDebugLogging", "unknown log category \"%s\"",
                              categories && categories[i] ? categories[i] : "(null)"));
  }
  f->logging = loggingOn != fmi2False;
  if (f->logging) hlc_log_set_level(HLC_LOG_INFO);
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  (void)visible;
  if (!cb) return NULL;
  env2 *e = calloc(1, sizeof *e);
  if (!e) return NULL;
  e->cb = *cb;
  if (type != fmi2CoSimulation && type != fmi2ModelExchange) {
    if (cb->logger)
      cb->logger(cb->componentEnvironment, name ? name : "?", fmi2Error, "logStatusError",
                 "fmi2Instantiate: unknown FMU type %d", (int)type);
    free(e);
    return NULL;
  }
#if !defined(HLC_FMU_CS)
  if (type == fmi2CoSimulation) {
    if (cb->logger)
      cb->logger(cb->componentEnvironment, name ? name : "?", fmi2Error, "logStatusError",
                 "%s", "fmi2Instantiate: this FMU was built for model exchange only");
    free(e);
    return NULL;
  }
#endif
#if !defined(HLC_FMU_ME)
  if (type == fmi2ModelExchange) {
    if (cb->logger)
      cb->logger(cb->componentEnvironment, name ? name : "?", fmi2Error, "logStatusError",
                 "%s", "fmi2Instantiate: this FMU was built for co-simulation only");
    free(e);
    return NULL;
  }
#endif
  char dir[4096];
  int have_dir = resources && hlc_fmu_uri_path(resources, dir, sizeof dir) == 0;
  hlc_fmu *f = hlc_fmu_new(name, guid, type == fmi2CoSimulation, loggingOn != fmi2False,
                           logger2, e, have_dir ? dir : NULL);
  if (!f) free(e);
  return f;
}

void fmi2FreeInstance(fmi2Component c) {
  hlc_fmu *f = c;
  if (!f) return;
  void *e = f->env;
  hlc_fmu_free(f);
  free(e);
}

#define ALL_BUT(x) (((1u << (FMU_ERROR + 1)) - 1) & ~(x))

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi2SetupExperiment", 1u << FMU_INSTANTIATED);
  if (rc == HLC_FMU_OK)
    rc = hlc_fmu_setup(f, toleranceDefined != fmi2False, tolerance, startTime,
                       stopTimeDefined != fmi2False, stopTime);
  return st(rc);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi2EnterInitializationMode", 1u << FMU_INSTANTIATED);
  return st(rc == HLC_FMU_OK ? hlc_fmu_enter_init(f) : rc);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi2ExitInitializationMode", 1u << FMU_INIT);
  return st(rc == HLC_FMU_OK ? hlc_fmu_exit_init(f) : rc);
}

fmi2Status fmi2Terminate(fmi2Component c) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi2Terminate", (1u << FMU_STEP) | (1u << FMU_EVENT) |
                           (1u << FMU_CONTINUOUS));
  return st(rc == HLC_FMU_OK ? hlc_fmu_terminate(f) : rc);
}

fmi2Status fmi2Reset(fmi2Component c) {
  INSTANCE(c);
  return st(hlc_fmu_reset(f));
}

/* --- values ----------------------------------------------------------------------------- */

#define CHUNK 256

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
  INSTANCE(c);
  return st(hlc_fmu_get(f, "fmi2GetReal", HLC_TYPE_REAL, vr, n, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
  INSTANCE(c);
  return st(hlc_fmu_set(f, "fmi2SetReal", HLC_TYPE_REAL, vr, n, value));
}

/* Integer and Boolean values go through doubles, in chunks (no allocation). */
static fmi2Status get_ints(hlc_fmu *f, const char *func, int type,
                           const fmi2ValueReference vr[], size_t n, int *out) {
  double buf[CHUNK];
  if (n > 0 && (!vr || !out)) return st(hlc_fmu_error(f, func, "NULL array"));
  for (size_t k = 0; k < n; k += CHUNK) {
    size_t m = n - k < CHUNK ? n - k : CHUNK;
    int rc = hlc_fmu_get(f, func, type, vr + k, m, buf);
    if (rc != HLC_FMU_OK) return st(rc);
    for (size_t i = 0; i < m; i++) out[k + i] = (int)buf[i];
  }
  return fmi2OK;
}

static fmi2Status set_ints(hlc_fmu *f, const char *func, int type,
                           const fmi2ValueReference vr[], size_t n, const int *in) {
  double buf[CHUNK];
  if (n > 0 && (!vr || !in)) return st(hlc_fmu_error(f, func, "NULL array"));
  for (size_t k = 0; k < n; k += CHUNK) {
    size_t m = n - k < CHUNK ? n - k : CHUNK;
    for (size_t i = 0; i < m; i++)
      buf[i] = type == HLC_TYPE_BOOLEAN ? (in[k + i] != fmi2False ? 1.0 : 0.0) : (double)in[k + i];
    int rc = hlc_fmu_set(f, func, type, vr + k, m, buf);
    if (rc != HLC_FMU_OK) return st(rc);
  }
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
  INSTANCE(c);
  return get_ints(f, "fmi2GetInteger", HLC_TYPE_INTEGER, vr, n, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
  INSTANCE(c);
  return get_ints(f, "fmi2GetBoolean", HLC_TYPE_BOOLEAN, vr, n, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
  INSTANCE(c);
  return set_ints(f, "fmi2SetInteger", HLC_TYPE_INTEGER, vr, n, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
  INSTANCE(c);
  return set_ints(f, "fmi2SetBoolean", HLC_TYPE_BOOLEAN, vr, n, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
  INSTANCE(c);
  (void)value;
  if (n == 0) return fmi2OK;
  return st(hlc_fmu_error(f, "fmi2GetString", "value reference %u: the model has no String "
                          "variables", vr ? vr[0] : 0u));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
  INSTANCE(c);
  (void)value;
  if (n == 0) return fmi2OK;
  return st(hlc_fmu_error(f, "fmi2SetString", "value reference %u: the model has no String "
                          "variables", vr ? vr[0] : 0u));
}

/* --- not supported (capability flags false) ---------------------------------------------- */

static fmi2Status unsupported(fmi2Component c, const char *func) {
  INSTANCE(c);
  return st(hlc_fmu_error(f, func, "not supported by this FMU"));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
  (void)s;
  return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
  (void)s;
  return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
  (void)s;
  return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
  (void)s;
  (void)size;
  return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) {
  (void)s;
  (void)b;
  (void)size;
  return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size,
                                   fmi2FMUstate *s) {
  (void)s;
  (void)b;
  (void)size;
  return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vu[],
                                        size_t nu, const fmi2ValueReference vk[], size_t nk,
                                        const fmi2Real dvk[], fmi2Real dvu[]) {
  (void)vu; (void)nu; (void)vk; (void)nk; (void)dvk; (void)dvu;
  return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* --- model exchange ------------------------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
  INSTANCE(c);
  return st(hlc_fmu_enter_event_mode(f));
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
  INSTANCE(c);
  if (!info) return st(hlc_fmu_error(f, "fmi2NewDiscreteStates", "NULL event info"));
  int changed = 0, terminate = 0, defined = 0;
  hlc_real next = 0;
  int rc = hlc_fmu_update_discrete(f, &changed, &terminate, &defined, &next);
  info->newDiscreteStatesNeeded = fmi2False;
  info->terminateSimulation = terminate ? fmi2True : fmi2False;
  info->nominalsOfContinuousStatesChanged = fmi2False;
  info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
  info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
  info->nextEventTime = next;
  return st(rc);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
  INSTANCE(c);
  return st(hlc_fmu_enter_continuous(f));
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminate) {
  INSTANCE(c);
  (void)noSetFMUStatePriorToCurrentPoint;
  int rc = hlc_fmu_completed_step(f, "fmi2CompletedIntegratorStep");
  if (rc != HLC_FMU_OK) return st(rc);
  if (!enterEventMode || !terminate)
    return st(hlc_fmu_error(f, "fmi2CompletedIntegratorStep", "NULL argument"));
  *enterEventMode = fmi2False;
  *terminate = fmi2False;
  return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  INSTANCE(c);
  return st(hlc_fmu_set_time(f, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
  INSTANCE(c);
  return st(hlc_fmu_set_states(f, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
  INSTANCE(c);
  return st(hlc_fmu_get_derivatives(f, dx, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real g[], size_t ni) {
  INSTANCE(c);
  return st(hlc_fmu_get_indicators(f, g, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
  INSTANCE(c);
  return st(hlc_fmu_get_states(f, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nom[], size_t nx) {
  INSTANCE(c);
  return st(hlc_fmu_get_nominals(f, nom, nx));
}

/* --- co-simulation ------------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr; (void)n; (void)order; (void)value;
  return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
  (void)vr; (void)n; (void)order; (void)value;
  return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  INSTANCE(c);
  (void)noSetFMUStatePriorToCurrentPoint;
  return st(hlc_fmu_do_step(f, t, h));
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
  INSTANCE(c);
  if (s != fmi2LastSuccessfulTime || !value || !f->cs)
    return st(hlc_fmu_error(f, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime of a "
                            "co-simulation instance is available"));
  *value = f->last_time;
  return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
  INSTANCE(c);
  if (s != fmi2Terminated || !value || !f->cs)
    return st(hlc_fmu_error(f, "fmi2GetBooleanStatus", "only fmi2Terminated of a "
                            "co-simulation instance is available"));
  *value = f->terminated ? fmi2True : fmi2False;
  return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetStringStatus");
}
