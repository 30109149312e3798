/* featherbond: the FMI 3.0 interface (model exchange or co-simulation) over fb_core.h.
 * Only Float64 variables exist; every other type's getter and setter reports an error. */
#include <stdio.h>

#include "fmi3Functions.h"
#include "fb_core.h"

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_STEP, M_TERMINATED } fb_mode;

typedef struct {
    fb_state s;
    fb_mode mode;
    int cs;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging;
} fb_inst;

static void fb_log(fb_inst *c, fmi3Status st, const char *msg) {
    if (c && c->log) c->log(c->env, st, st == fmi3OK ? "logAll" : "logStatusError", msg);
}

static fb_inst *fb_new(fmi3String name, fmi3String token, fmi3InstanceEnvironment env,
                       fmi3LogMessageCallback log, int cs) {
    fb_inst *c;
    if (token && strcmp(token, FB_TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError",
                     "instantiationToken does not match this FMU's modelDescription.xml");
        return NULL;
    }
    c = (fb_inst *)calloc(1, sizeof(fb_inst));
    if (!c) return NULL;
    c->name = (char *)malloc(strlen(name ? name : "") + 1);
    if (c->name) strcpy(c->name, name ? name : "");
    c->env = env;
    c->log = log;
    c->cs = cs;
    c->mode = M_INSTANTIATED;
    fb_init_values(&c->s);
    return c;
}

#define INST fb_inst *c = (fb_inst *)instance; if (!c) return fmi3Error
#define NOT_SUPPORTED(what) { (void)instance; \
    fb_log((fb_inst *)instance, fmi3Error, what " is not supported by this FMU"); \
    return fmi3Error; }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    INST;
    (void)nCategories; (void)categories;
    c->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible; (void)loggingOn;
#if FB_HAS_ME
    return (fmi3Instance)fb_new(instanceName, instantiationToken, instanceEnvironment,
                                logMessage, 0);
#else
    (void)instanceName; (void)instantiationToken; (void)instanceEnvironment; (void)logMessage;
    return NULL;
#endif
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)loggingOn; (void)eventModeUsed;
    (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
#if FB_HAS_CS
    return (fmi3Instance)fb_new(instanceName, instantiationToken, instanceEnvironment,
                                logMessage, 1);
#else
    (void)instanceName; (void)instantiationToken; (void)instanceEnvironment; (void)logMessage;
    return NULL;
#endif
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)instanceEnvironment; (void)clockUpdate; (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "scheduled execution is not supported by this FMU");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    fb_inst *c = (fb_inst *)instance;
    if (!c) return;
    free(c->name);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    INST;
    (void)stopTimeDefined; (void)stopTime;
    if (toleranceDefined && tolerance > 0.0) c->s.rtol = tolerance;
    c->s.t = startTime;
    c->s.dx_ok = c->s.y_ok = 0;
    c->mode = M_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    INST;
    if (fb_update(&c->s)) { fb_log(c, fmi3Error, "the model's equations failed"); return fmi3Error; }
    c->mode = c->cs ? M_STEP : M_EVENT;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { INST; c->mode = M_EVENT; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { INST; c->mode = M_TERMINATED; return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance instance) {
    INST;
    fb_init_values(&c->s);
    c->mode = M_INSTANTIATED;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    size_t i;
    INST;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        int r = fb_get(&c->s, valueReferences[i], &values[i]);
        if (r == 1) { fb_log(c, fmi3Error, "fmi3GetFloat64: unknown value reference"); return fmi3Error; }
        if (r == 2) { fb_log(c, fmi3Error, "the model's equations failed"); return fmi3Error; }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    size_t i;
    int states = 0;
    INST;
    if (nValues < nValueReferences) return fmi3Error;
    states = c->mode == M_INSTANTIATED || c->mode == M_INIT;
    for (i = 0; i < nValueReferences; i++) {
        if (fb_set(&c->s, valueReferences[i], values[i], states)) {
            char msg[128];
            snprintf(msg, sizeof msg, "fmi3SetFloat64: value reference %u cannot be set now",
                     (unsigned)valueReferences[i]);
            fb_log(c, fmi3Error, msg);
            return fmi3Error;
        }
    }
    return fmi3OK;
}

/* other types: none in this FMU */
#define NO_GET(T, Name) fmi3Status Name(fmi3Instance instance, const fmi3ValueReference vr[], \
    size_t nvr, T values[], size_t nValues) { (void)vr; (void)values; (void)nValues; \
    if (nvr == 0) return fmi3OK; NOT_SUPPORTED(#Name) }
#define NO_SET(T, Name) fmi3Status Name(fmi3Instance instance, const fmi3ValueReference vr[], \
    size_t nvr, const T values[], size_t nValues) { (void)vr; (void)values; (void)nValues; \
    if (nvr == 0) return fmi3OK; NOT_SUPPORTED(#Name) }
NO_GET(fmi3Float32, fmi3GetFloat32) NO_SET(fmi3Float32, fmi3SetFloat32)
NO_GET(fmi3Int8, fmi3GetInt8) NO_SET(fmi3Int8, fmi3SetInt8)
NO_GET(fmi3UInt8, fmi3GetUInt8) NO_SET(fmi3UInt8, fmi3SetUInt8)
NO_GET(fmi3Int16, fmi3GetInt16) NO_SET(fmi3Int16, fmi3SetInt16)
NO_GET(fmi3UInt16, fmi3GetUInt16) NO_SET(fmi3UInt16, fmi3SetUInt16)
NO_GET(fmi3Int32, fmi3GetInt32) NO_SET(fmi3Int32, fmi3SetInt32)
NO_GET(fmi3UInt32, fmi3GetUInt32) NO_SET(fmi3UInt32, fmi3SetUInt32)
NO_GET(fmi3Int64, fmi3GetInt64) NO_SET(fmi3Int64, fmi3SetInt64)
NO_GET(fmi3UInt64, fmi3GetUInt64) NO_SET(fmi3UInt64, fmi3SetUInt64)
NO_GET(fmi3Boolean, fmi3GetBoolean) NO_SET(fmi3Boolean, fmi3SetBoolean)
NO_GET(fmi3String, fmi3GetString) NO_SET(fmi3String, fmi3SetString)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    NOT_SUPPORTED("fmi3GetBinary")
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    NOT_SUPPORTED("fmi3SetBinary")
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    (void)vr; (void)values; if (nvr == 0) return fmi3OK; NOT_SUPPORTED("fmi3GetClock")
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    (void)vr; (void)values; if (nvr == 0) return fmi3OK; NOT_SUPPORTED("fmi3SetClock")
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    NOT_SUPPORTED("fmi3GetNumberOfVariableDependencies (see ModelStructure)")
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    NOT_SUPPORTED("fmi3GetVariableDependencies (see ModelStructure)")
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState; NOT_SUPPORTED("fmi3GetFMUState")
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    (void)FMUState; NOT_SUPPORTED("fmi3SetFMUState")
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState; NOT_SUPPORTED("fmi3FreeFMUState")
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)FMUState; (void)size; NOT_SUPPORTED("fmi3SerializedFMUStateSize")
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    (void)FMUState; (void)serializedState; (void)size; NOT_SUPPORTED("fmi3SerializeFMUState")
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    (void)FMUState; (void)serializedState; (void)size;
    NOT_SUPPORTED("fmi3DeserializeFMUState")
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    NOT_SUPPORTED("fmi3GetDirectionalDerivative")
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    NOT_SUPPORTED("fmi3GetAdjointDerivative")
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3EnterConfigurationMode")
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3ExitConfigurationMode")
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    NOT_SUPPORTED("clocks")
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; NOT_SUPPORTED("clocks")
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { INST; (void)c; return fmi3OK; }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    INST;
    (void)c;
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---- model exchange ---- */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    INST; c->mode = M_CONT; return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    INST;
    (void)c; (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    INST;
    c->s.t = time;
    c->s.dx_ok = c->s.y_ok = 0;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    INST;
    if (nContinuousStates != FB_NX) return fmi3Error;
    if (FB_NX > 0) memcpy(c->s.x, continuousStates, sizeof(double) * FB_NX);
    c->s.dx_ok = c->s.y_ok = 0;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    INST;
    if (nContinuousStates != FB_NX) return fmi3Error;
    if (fb_update(&c->s)) { fb_log(c, fmi3Error, "the model's equations failed"); return fmi3Error; }
    if (!fb_finite(c->s.dx, FB_NX)) {
        fb_log(c, fmi3Error, "a state derivative is not finite");
        return fmi3Error;
    }
    if (FB_NX > 0) memcpy(derivatives, c->s.dx, sizeof(double) * FB_NX);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    INST; (void)c; (void)eventIndicators;
    return nEventIndicators == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    INST;
    if (nContinuousStates != FB_NX) return fmi3Error;
    if (FB_NX > 0) memcpy(continuousStates, c->s.x, sizeof(double) * FB_NX);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    static const double nominal[] = FB_NOMINAL;
    INST; (void)c;
    if (nContinuousStates != FB_NX) return fmi3Error;
    if (FB_NX > 0) memcpy(nominals, nominal, sizeof(double) * FB_NX);
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    INST; (void)c; *nEventIndicators = 0; return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    INST; (void)c; *nContinuousStates = FB_NX; return fmi3OK;
}

/* ---- co-simulation ---- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { INST; c->mode = M_STEP; return fmi3OK; }

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    NOT_SUPPORTED("fmi3GetOutputDerivatives")
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    int r;
    INST;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (!c->cs) { fb_log(c, fmi3Error, "fmi3DoStep: not a co-simulation instance"); return fmi3Error; }
    if (fabs(currentCommunicationPoint - c->s.t) > 1e-9 * (1.0 + fabs(c->s.t))) {
        fb_log(c, fmi3Error, "fmi3DoStep: currentCommunicationPoint is not the FMU's time");
        return fmi3Error;
    }
    c->s.t = currentCommunicationPoint;
    r = fb_integrate(&c->s, currentCommunicationPoint + communicationStepSize);
    if (lastSuccessfulTime) *lastSuccessfulTime = c->s.t;
    if (r) {
        static const char *why[] = {"", "the model's equations failed",
                                    "too many integration steps in one communication step",
                                    "the integration step size fell to zero"};
        fb_log(c, fmi3Error, why[r]);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime; NOT_SUPPORTED("fmi3ActivateModelPartition")
}
