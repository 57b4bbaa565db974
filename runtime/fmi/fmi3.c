/*
 * fmi3.c -- the FMI 3.0 API over fmu_core.c: co-simulation (no event mode, no early return,
 * no intermediate updates: CVODE handles events inside the step) and model exchange (the
 * model's zero crossings as event indicators, one fmi3UpdateDiscreteStates runs the whole event
 * iteration). Scheduled execution is not offered (NULL with a logged message), and neither are
 * FMU states, derivatives, clocks, or variables of types the model does not have: those
 * functions log and return fmi3Error.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_core.h"

typedef struct env3 {
  fmi3InstanceEnvironment env;
  fmi3LogMessageCallback log;
} env3;

static const fmi3Status STATUS[] = {fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal};

static fmi3Status st(int rc) { return rc >= 0 && rc <= HLC_FMU_FATAL ? STATUS[rc] : fmi3Error; }

static void logger3(hlc_fmu *f, int status, const char *category, const char *msg) {
  env3 *e = f->env;
  if (e && e->log) e->log(e->env, st(status), category, msg);
}

#define INSTANCE(c) hlc_fmu *f = (hlc_fmu *)(c); if (!f) return fmi3Error

static fmi3Status unsupported(fmi3Instance c, const char *func) {
  INSTANCE(c);
  return st(hlc_fmu_error(f, func, "not supported by this FMU"));
}

const char *fmi3GetVersion(void) { return fmi3Version; }

static const char *const CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusError",
                                         "logAll"};

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t n,
                               const fmi3String categories[]) {
  INSTANCE(c);
  for (size_t i = 0; i < n; i++) {
    int known = 0;
    for (size_t k = 0; k < sizeof CATEGORIES / sizeof CATEGORIES[0]; k++)
      if (categories && categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) known = 1;
    if (!known)
      return st(hlc_fmu_error(f, "fmi3SetDebugLogging", "unknown log category \"%s\"",
                              categories && categories[i] ? categories[i] : "(null)"));
  }
  f->logging = loggingOn;
  if (f->logging) hlc_log_set_level(HLC_LOG_INFO);
  return fmi3OK;
}

static void refuse(fmi3InstanceEnvironment env, fmi3LogMessageCallback log, const char *msg) {
  if (log) log(env, fmi3Error, "logStatusError", msg);
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3String resourcePath,
                                int cs, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment instanceEnvironment,
                                fmi3LogMessageCallback logMessage) {
  env3 *e = calloc(1, sizeof *e);
  if (!e) return NULL;
  e->env = instanceEnvironment;
  e->log = logMessage;
  hlc_fmu *f = hlc_fmu_new(name, token, cs, loggingOn, logger3, e, resourcePath);
  if (!f) free(e);
  return f;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
  (void)visible; (void)earlyReturnAllowed;
  (void)requiredIntermediateVariables; (void)intermediateUpdate;
  if (eventModeUsed) {
    refuse(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: this FMU has no "
           "event mode (hasEventMode=false): events are handled inside fmi3DoStep");
    return NULL;
  }
  if (nRequiredIntermediateVariables > 0) {
    refuse(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: intermediate "
           "variable access is not supported");
    return NULL;
  }
#if defined(HLC_FMU_CS)
  return instantiate(name, token, resourcePath, 1, loggingOn, instanceEnvironment, logMessage);
#else
  (void)name; (void)token; (void)resourcePath; (void)loggingOn;
  refuse(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: this FMU was built "
         "for model exchange only");
  return NULL;
#endif
}

fmi3Instance fmi3InstantiateModelExchange(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage) {
  (void)visible;
#if defined(HLC_FMU_ME)
  return instantiate(name, token, resourcePath, 0, loggingOn, instanceEnvironment, logMessage);
#else
  (void)name; (void)token; (void)resourcePath; (void)loggingOn;
  refuse(instanceEnvironment, logMessage, "fmi3InstantiateModelExchange: this FMU was built "
         "for co-simulation only");
  return NULL;
#endif
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
  (void)name; (void)token; (void)resourcePath; (void)visible; (void)loggingOn;
  (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
  refuse(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution: this FMU offers "
         "co-simulation only");
  return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
  hlc_fmu *f = c;
  if (!f) return;
  void *e = f->env;
  hlc_fmu_free(f);
  free(e);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi3EnterInitializationMode", 1u << FMU_INSTANTIATED);
  if (rc == HLC_FMU_OK)
    rc = hlc_fmu_setup(f, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
  if (rc == HLC_FMU_OK) rc = hlc_fmu_enter_init(f);
  return st(rc);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi3ExitInitializationMode", 1u << FMU_INIT);
  return st(rc == HLC_FMU_OK ? hlc_fmu_exit_init(f) : rc);
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
  INSTANCE(c);
  return st(hlc_fmu_enter_event_mode(f));
}

fmi3Status fmi3Terminate(fmi3Instance c) {
  INSTANCE(c);
  int rc = hlc_fmu_allowed(f, "fmi3Terminate", (1u << FMU_STEP) | (1u << FMU_EVENT) |
                           (1u << FMU_CONTINUOUS));
  return st(rc == HLC_FMU_OK ? hlc_fmu_terminate(f) : rc);
}

fmi3Status fmi3Reset(fmi3Instance c) {
  INSTANCE(c);
  return st(hlc_fmu_reset(f));
}

/* --- values (scalars only: nValues must equal nValueReferences) ----------------------------- */

#define CHUNK 256

static int counts(hlc_fmu *f, const char *func, size_t nvr, size_t nv) {
  if (nvr != nv)
    return hlc_fmu_error(f, func, "%zu values for %zu value references (the model has "
                         "scalars only)", nv, nvr);
  return HLC_FMU_OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
  INSTANCE(c);
  int rc = counts(f, "fmi3GetFloat64", nvr, nValues);
  return st(rc != HLC_FMU_OK ? rc : hlc_fmu_get(f, "fmi3GetFloat64", HLC_TYPE_REAL, vr, nvr,
                                                values));
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
  INSTANCE(c);
  int rc = counts(f, "fmi3SetFloat64", nvr, nValues);
  return st(rc != HLC_FMU_OK ? rc : hlc_fmu_set(f, "fmi3SetFloat64", HLC_TYPE_REAL, vr, nvr,
                                                values));
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues) {
  INSTANCE(c);
  static const char *func = "fmi3GetInt32";
  double buf[CHUNK];
  int rc = counts(f, func, nvr, nValues);
  if (rc == HLC_FMU_OK && nvr > 0 && (!vr || !values)) rc = hlc_fmu_error(f, func, "NULL array");
  for (size_t k = 0; rc == HLC_FMU_OK && k < nvr; k += CHUNK) {
    size_t m = nvr - k < CHUNK ? nvr - k : CHUNK;
    rc = hlc_fmu_get(f, func, HLC_TYPE_INTEGER, vr + k, m, buf);
    for (size_t i = 0; rc == HLC_FMU_OK && i < m; i++) values[k + i] = (fmi3Int32)buf[i];
  }
  return st(rc);
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues) {
  INSTANCE(c);
  static const char *func = "fmi3SetInt32";
  double buf[CHUNK];
  int rc = counts(f, func, nvr, nValues);
  if (rc == HLC_FMU_OK && nvr > 0 && (!vr || !values)) rc = hlc_fmu_error(f, func, "NULL array");
  for (size_t k = 0; rc == HLC_FMU_OK && k < nvr; k += CHUNK) {
    size_t m = nvr - k < CHUNK ? nvr - k : CHUNK;
    for (size_t i = 0; i < m; i++) buf[i] = values[k + i];
    rc = hlc_fmu_set(f, func, HLC_TYPE_INTEGER, vr + k, m, buf);
  }
  return st(rc);
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues) {
  INSTANCE(c);
  static const char *func = "fmi3GetBoolean";
  double buf[CHUNK];
  int rc = counts(f, func, nvr, nValues);
  if (rc == HLC_FMU_OK && nvr > 0 && (!vr || !values)) rc = hlc_fmu_error(f, func, "NULL array");
  for (size_t k = 0; rc == HLC_FMU_OK && k < nvr; k += CHUNK) {
    size_t m = nvr - k < CHUNK ? nvr - k : CHUNK;
    rc = hlc_fmu_get(f, func, HLC_TYPE_BOOLEAN, vr + k, m, buf);
    for (size_t i = 0; rc == HLC_FMU_OK && i < m; i++) values[k + i] = buf[i] != 0.0;
  }
  return st(rc);
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
  INSTANCE(c);
  static const char *func = "fmi3SetBoolean";
  double buf[CHUNK];
  int rc = counts(f, func, nvr, nValues);
  if (rc == HLC_FMU_OK && nvr > 0 && (!vr || !values)) rc = hlc_fmu_error(f, func, "NULL array");
  for (size_t k = 0; rc == HLC_FMU_OK && k < nvr; k += CHUNK) {
    size_t m = nvr - k < CHUNK ? nvr - k : CHUNK;
    for (size_t i = 0; i < m; i++) buf[i] = values[k + i] ? 1.0 : 0.0;
    rc = hlc_fmu_set(f, func, HLC_TYPE_BOOLEAN, vr + k, m, buf);
  }
  return st(rc);
}

/* --- co-simulation ------------------------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance c) {
  INSTANCE(c);
  /* without event mode the instance is in step mode right after initialization */
  return st(hlc_fmu_allowed(f, "fmi3EnterStepMode", 1u << FMU_STEP));
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
  INSTANCE(c);
  (void)noSetFMUStatePriorToCurrentPoint;
  if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
    return st(hlc_fmu_error(f, "fmi3DoStep", "NULL output argument"));
  int rc = hlc_fmu_do_step(f, t, h);
  *eventHandlingNeeded = fmi3False;
  *earlyReturn = fmi3False;
  *terminateSimulation = f->terminated ? fmi3True : fmi3False;
  *lastSuccessfulTime = f->last_time;
  /* a terminate() inside the step: the step ended early at lastSuccessfulTime */
  if (rc == HLC_FMU_DISCARD && f->terminated) rc = HLC_FMU_OK;
  return st(rc);
}

/* --- model exchange ------------------------------------------------------------------------ */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
  INSTANCE(c);
  if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
      !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
    return st(hlc_fmu_error(f, "fmi3UpdateDiscreteStates", "NULL output argument"));
  int changed = 0, terminate = 0, defined = 0;
  hlc_real next = 0;
  int rc = hlc_fmu_update_discrete(f, &changed, &terminate, &defined, &next);
  *discreteStatesNeedUpdate = fmi3False; /* the whole event iteration ran */
  *terminateSimulation = terminate ? fmi3True : fmi3False;
  *nominalsOfContinuousStatesChanged = fmi3False;
  *valuesOfContinuousStatesChanged = changed ? fmi3True : fmi3False;
  *nextEventTimeDefined = defined ? fmi3True : fmi3False;
  *nextEventTime = next;
  return st(rc);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
  INSTANCE(c);
  return st(hlc_fmu_enter_continuous(f));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
  INSTANCE(c);
  (void)noSetFMUStatePriorToCurrentPoint;
  int rc = hlc_fmu_completed_step(f, "fmi3CompletedIntegratorStep");
  if (rc != HLC_FMU_OK) return st(rc);
  if (!enterEventMode || !terminateSimulation)
    return st(hlc_fmu_error(f, "fmi3CompletedIntegratorStep", "NULL argument"));
  *enterEventMode = fmi3False;
  *terminateSimulation = fmi3False;
  return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
  INSTANCE(c);
  return st(hlc_fmu_set_time(f, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
  INSTANCE(c);
  return st(hlc_fmu_set_states(f, x, n));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
  INSTANCE(c);
  return st(hlc_fmu_get_derivatives(f, dx, n));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 g[], size_t n) {
  INSTANCE(c);
  return st(hlc_fmu_get_indicators(f, g, n));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
  INSTANCE(c);
  return st(hlc_fmu_get_states(f, x, n));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nom[], size_t n) {
  INSTANCE(c);
  return st(hlc_fmu_get_nominals(f, nom, n));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
  INSTANCE(c);
  if (!n) return st(hlc_fmu_error(f, "fmi3GetNumberOfEventIndicators", "NULL argument"));
  *n = (size_t)f->m->n_zero_crossings;
  return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
  INSTANCE(c);
  if (!n) return st(hlc_fmu_error(f, "fmi3GetNumberOfContinuousStates", "NULL argument"));
  *n = (size_t)f->m->n_states;
  return fmi3OK;
}

/* --- not supported (capability flags false; the model has no such variables) ---------------- */

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Float32 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetFloat32");
}

fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Int8 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetInt8");
}

fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt8 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetUInt8");
}

fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Int16 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetInt16");
}

fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt16 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetUInt16");
}

fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt32 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetUInt32");
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Int64 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetInt64");
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt64 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetUInt64");
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3String values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetString");
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, size_t valueSizes[], fmi3Binary values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)valueSizes; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Clock values[]) {
  (void)valueReferences; (void)nValueReferences; (void)values;
  return unsupported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Float32 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetFloat32");
}

fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Int8 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetInt8");
}

fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt8 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetUInt8");
}

fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Int16 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetInt16");
}

fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt16 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetUInt16");
}

fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt32 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetUInt32");
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Int64 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetInt64");
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt64 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetUInt64");
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3String values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetString");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[],
    size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)valueSizes; (void)values; (void)nValues;
  return unsupported(instance, "fmi3SetBinary");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Clock values[]) {
  (void)valueReferences; (void)nValueReferences; (void)values;
  return unsupported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
    fmi3ValueReference valueReference, size_t* nDependencies) {
  (void)valueReference; (void)nDependencies;
  return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
    size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
    size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
    size_t nDependencies) {
  (void)dependent; (void)elementIndicesOfDependent; (void)independents;
  (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
  return unsupported(instance, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
  (void)FMUState;
  return unsupported(instance, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
  (void)FMUState;
  return unsupported(instance, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
  (void)FMUState;
  return unsupported(instance, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t* size) {
  (void)FMUState; (void)size;
  return unsupported(instance, "fmi3SerializedFMUStateSize");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
    fmi3Byte serializedState[], size_t size) {
  (void)FMUState; (void)serializedState; (void)size;
  return unsupported(instance, "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
    size_t size, fmi3FMUState* FMUState) {
  (void)serializedState; (void)size; (void)FMUState;
  return unsupported(instance, "fmi3DeserializeFMUState");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
    const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[],
    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
    size_t nSensitivity) {
  (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
  (void)sensitivity; (void)nSensitivity;
  return unsupported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
    size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
    const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
  (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
  (void)sensitivity; (void)nSensitivity;
  return unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
  
  return unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
  
  return unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 intervals[],
    fmi3IntervalQualifier qualifiers[]) {
  (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
  return unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[],
    fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
  (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
  (void)qualifiers;
  return unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Float64 shifts[]) {
  (void)valueReferences; (void)nValueReferences; (void)shifts;
  return unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[],
    fmi3UInt64 resolutions[]) {
  (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
  return unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const fmi3Float64 intervals[]) {
  (void)valueReferences; (void)nValueReferences; (void)intervals;
  return unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
  (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
  return unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Float64 shifts[]) {
  (void)valueReferences; (void)nValueReferences; (void)shifts;
  return unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
  (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
  return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
  
  return unsupported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
    const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
  (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
  return unsupported(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
    fmi3Float64 activationTime) {
  (void)clockReference; (void)activationTime;
  return unsupported(instance, "fmi3ActivateModelPartition");
}

