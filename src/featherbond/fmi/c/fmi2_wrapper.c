/* featherbond: the FMI 2.0 interface (model exchange or co-simulation) over fb_core.h.
 * Only Real variables exist; Integer, Boolean and String getters and setters report an error. */
#include <stdio.h>

#include "fmi2Functions.h"
#include "fb_core.h"

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_STEP, M_TERMINATED } fb_mode;

typedef struct {
    fb_state s;
    fb_mode mode;
    int cs;
    fmi2CallbackFunctions cb;
    char *name;
    int logging;
} fb_inst;

static void fb_log(fb_inst *c, fmi2Status st, const char *msg) {
    if (c && c->cb.logger)
        c->cb.logger(c->cb.componentEnvironment, c->name ? c->name : "", st,
                     st == fmi2OK ? "logAll" : "logStatusError", "%s", msg);
}

#define INST fb_inst *c = (fb_inst *)comp; if (!c) return fmi2Error
#define NOT_SUPPORTED(what) { fb_log((fb_inst *)comp, fmi2Error, \
    what " is not supported by this FMU"); return fmi2Error; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    INST;
    (void)nCategories; (void)categories;
    c->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    fb_inst *c;
    (void)fmuResourceLocation; (void)visible; (void)loggingOn;
    if (!functions) return NULL;
    if ((fmuType == fmi2ModelExchange && !FB_HAS_ME) || (fmuType == fmi2CoSimulation && !FB_HAS_CS)) {
        if (functions->logger) functions->logger(functions->componentEnvironment, instanceName,
                                                 fmi2Error, "logStatusError",
                                                 "this FMU does not offer that interface");
        return NULL;
    }
    if (fmuGUID && strcmp(fmuGUID, FB_TOKEN) != 0) {
        if (functions->logger) functions->logger(functions->componentEnvironment, instanceName,
                                                 fmi2Error, "logStatusError",
                                                 "guid does not match this FMU's modelDescription.xml");
        return NULL;
    }
    c = (fb_inst *)calloc(1, sizeof(fb_inst));
    if (!c) return NULL;
    c->cb = *functions;
    c->name = (char *)malloc(strlen(instanceName ? instanceName : "") + 1);
    if (c->name) strcpy(c->name, instanceName ? instanceName : "");
    c->cs = fmuType == fmi2CoSimulation;
    c->mode = M_INSTANTIATED;
    fb_init_values(&c->s);
    return (fmi2Component)c;
}

void fmi2FreeInstance(fmi2Component comp) {
    fb_inst *c = (fb_inst *)comp;
    if (!c) return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INST;
    (void)stopTimeDefined; (void)stopTime;
    if (toleranceDefined && tolerance > 0.0) c->s.rtol = tolerance;
    c->s.t = startTime;
    c->s.dx_ok = c->s.y_ok = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) { INST; c->mode = M_INIT; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    INST;
    if (fb_update(&c->s)) { fb_log(c, fmi2Error, "the model's equations failed"); return fmi2Error; }
    c->mode = c->cs ? M_STEP : M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) { INST; c->mode = M_TERMINATED; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component comp) {
    INST;
    fb_init_values(&c->s);
    c->mode = M_INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    size_t i;
    INST;
    for (i = 0; i < nvr; i++) {
        int r = fb_get(&c->s, vr[i], &value[i]);
        if (r == 1 || vr[i] == 0) { fb_log(c, fmi2Error, "fmi2GetReal: unknown value reference"); return fmi2Error; }
        if (r == 2) { fb_log(c, fmi2Error, "the model's equations failed"); return fmi2Error; }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    size_t i;
    int states;
    INST;
    states = c->mode == M_INSTANTIATED || c->mode == M_INIT;
    for (i = 0; i < nvr; i++) {
        if (fb_set(&c->s, vr[i], value[i], states)) {
            char msg[128];
            snprintf(msg, sizeof msg, "fmi2SetReal: value reference %u cannot be set now",
                     (unsigned)vr[i]);
            fb_log(c, fmi2Error, msg);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

#define NO_GET(T, Name) fmi2Status Name(fmi2Component comp, const fmi2ValueReference vr[], \
    size_t nvr, T value[]) { (void)vr; (void)value; if (nvr == 0) return fmi2OK; \
    NOT_SUPPORTED(#Name) }
#define NO_SET(T, Name) fmi2Status Name(fmi2Component comp, const fmi2ValueReference vr[], \
    size_t nvr, const T value[]) { (void)vr; (void)value; if (nvr == 0) return fmi2OK; \
    NOT_SUPPORTED(#Name) }
NO_GET(fmi2Integer, fmi2GetInteger) NO_SET(fmi2Integer, fmi2SetInteger)
NO_GET(fmi2Boolean, fmi2GetBoolean) NO_SET(fmi2Boolean, fmi2SetBoolean)
NO_GET(fmi2String, fmi2GetString) NO_SET(fmi2String, fmi2SetString)

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)FMUstate; NOT_SUPPORTED("fmi2GetFMUstate")
}
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    (void)FMUstate; NOT_SUPPORTED("fmi2SetFMUstate")
}
fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)FMUstate; NOT_SUPPORTED("fmi2FreeFMUstate")
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate; (void)size; NOT_SUPPORTED("fmi2SerializedFMUstateSize")
}
fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    (void)FMUstate; (void)serializedState; (void)size; NOT_SUPPORTED("fmi2SerializeFMUstate")
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    (void)FMUstate; (void)serializedState; (void)size; NOT_SUPPORTED("fmi2DeSerializeFMUstate")
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    NOT_SUPPORTED("fmi2GetDirectionalDerivative")
}

/* ---- model exchange ---- */
fmi2Status fmi2EnterEventMode(fmi2Component comp) { INST; c->mode = M_EVENT; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    INST;
    (void)c;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) { INST; c->mode = M_CONT; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    INST;
    (void)c; (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    INST;
    c->s.t = time;
    c->s.dx_ok = c->s.y_ok = 0;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    INST;
    if (nx != FB_NX) return fmi2Error;
    if (FB_NX > 0) memcpy(c->s.x, x, sizeof(double) * FB_NX);
    c->s.dx_ok = c->s.y_ok = 0;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx) {
    INST;
    if (nx != FB_NX) return fmi2Error;
    if (fb_update(&c->s)) { fb_log(c, fmi2Error, "the model's equations failed"); return fmi2Error; }
    if (!fb_finite(c->s.dx, FB_NX)) {
        fb_log(c, fmi2Error, "a state derivative is not finite");
        return fmi2Error;
    }
    if (FB_NX > 0) memcpy(derivatives, c->s.dx, sizeof(double) * FB_NX);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real eventIndicators[], size_t ni) {
    INST; (void)c; (void)eventIndicators;
    return ni == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    INST;
    if (nx != FB_NX) return fmi2Error;
    if (FB_NX > 0) memcpy(x, c->s.x, sizeof(double) * FB_NX);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx) {
    static const double nominal[] = FB_NOMINAL;
    INST; (void)c;
    if (nx != FB_NX) return fmi2Error;
    if (FB_NX > 0) memcpy(x_nominal, nominal, sizeof(double) * FB_NX);
    return fmi2OK;
}

/* ---- co-simulation ---- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    NOT_SUPPORTED("fmi2SetRealInputDerivatives")
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    NOT_SUPPORTED("fmi2GetRealOutputDerivatives")
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    int r;
    INST;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c->cs) { fb_log(c, fmi2Error, "fmi2DoStep: not a co-simulation instance"); return fmi2Error; }
    if (fabs(currentCommunicationPoint - c->s.t) > 1e-9 * (1.0 + fabs(c->s.t))) {
        fb_log(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint is not the FMU's time");
        return fmi2Error;
    }
    c->s.t = currentCommunicationPoint;
    r = fb_integrate(&c->s, currentCommunicationPoint + communicationStepSize);
    if (r) {
        static const char *why[] = {"", "the model's equations failed",
                                    "too many integration steps in one communication step",
                                    "the integration step size fell to zero"};
        fb_log(c, fmi2Error, why[r]);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) { NOT_SUPPORTED("fmi2CancelStep") }

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; NOT_SUPPORTED("fmi2GetStatus")
}
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    INST;
    if (s == fmi2LastSuccessfulTime) { *value = c->s.t; return fmi2OK; }
    NOT_SUPPORTED("this fmi2GetRealStatus kind")
}
fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; NOT_SUPPORTED("fmi2GetIntegerStatus")
}
fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value; NOT_SUPPORTED("fmi2GetBooleanStatus")
}
fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; NOT_SUPPORTED("fmi2GetStringStatus")
}
