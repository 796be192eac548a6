/* The FMI 2.0 Co-Simulation functions a master's stepping loop uses, with the checks a
 * conformant FMU must make (NULL pointers, the state machine of §4.2.4, value references,
 * finite values, the communication point) and nothing more.
 *
 * Included at the end of a model's translation unit, after it has defined MODEL_PREFIX,
 * MODEL_GUID, the struct Model and these hooks:
 *   model_defaults(m)                      start values
 *   model_update_parameters(m)             calculated parameters, after parameters were set
 *   model_update_outputs(m, t)             outputs that follow from time and inputs
 *   model_exit_initialization(m, t)
 *   model_do_step(m, t, h, msg, n)         0, or non-zero with a message: fmi2Discard
 *   model_get(m, vr, &value)               VR_OK or VR_UNKNOWN
 *   model_set(m, vr, value, stepping, &touches_parameters)
 * The hooks are static, so the compiler sees through them as in a hand-written FMU; each
 * model's functions carry its prefix so that both models link into one program. */
#ifndef MODEL_PREFIX
#error "define MODEL_PREFIX before including fmi2_cs.h"
#endif

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FMI2_CAT_(a, b) a##b
#define FMI2_CAT(a, b) FMI2_CAT_(a, b)
#define FMI2(name) FMI2_CAT(MODEL_PREFIX, name)

enum {
    S_INSTANTIATED = 1 << 0,
    S_INITIALIZATION_MODE = 1 << 1,
    S_STEP_COMPLETE = 1 << 2,
    S_STEP_FAILED = 1 << 3,
    S_TERMINATED = 1 << 4,
    S_ERROR = 1 << 5
};
#define MASK_GET (S_INITIALIZATION_MODE | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define MASK_SET (S_INSTANTIATED | S_INITIALIZATION_MODE | S_STEP_COMPLETE)

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char name[64];
    int state;
    double time;
    int stop_defined;
    double stop_time;
    /* Lazy evaluation as in the Rust instance: parameters were written since the calculated
     * ones were derived; inputs or time changed since the outputs were computed. */
    int parameters_dirty;
    int outputs_dirty;
    Model m;
} Instance;

static const char *state_name(int state) {
    switch (state) {
    case S_INSTANTIATED: return "Instantiated";
    case S_INITIALIZATION_MODE: return "InitializationMode";
    case S_STEP_COMPLETE: return "StepComplete";
    case S_STEP_FAILED: return "StepFailed";
    case S_TERMINATED: return "Terminated";
    default: return "Error";
    }
}

static void report(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name, fmi2Status status,
                   const char *function, const char *fmt, va_list args) {
    if (!logger) return;
    char text[320];
    const int k = snprintf(text, sizeof text, "%s: ", function);
    vsnprintf(text + k, sizeof text - (size_t)k, fmt, args);
    logger(env, name, status, status == fmi2Discard ? "logStatusDiscard" : "logStatusError", "%s", text);
}

static fmi2Status fail(const Instance *c, fmi2Status status, const char *function, const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    report(c->logger, c->environment, c->name, status, function, fmt, args);
    va_end(args);
    return status;
}

static int allowed(const Instance *c, const char *function, int mask) {
    if (c->state & mask) return 1;
    fail(c, fmi2Error, function, "not allowed in state %s", state_name(c->state));
    return 0;
}

static void refresh(Instance *c) {
    if (c->parameters_dirty) {
        model_update_parameters(&c->m);
        c->parameters_dirty = 0;
    }
    if (c->outputs_dirty) {
        model_update_outputs(&c->m, c->time);
        c->outputs_dirty = 0;
    }
}

static fmi2Component refuse(const fmi2CallbackFunctions *functions, fmi2String name, const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    report(functions->logger, functions->componentEnvironment, name ? name : "", fmi2Error, "fmi2Instantiate", fmt, args);
    va_end(args);
    return NULL;
}

fmi2Component FMI2(fmi2Instantiate)(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                    fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                    fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    (void)loggingOn; /* the baseline logs only failures, which stay on */
    if (!functions) return NULL;
    if (!instanceName || !*instanceName) return refuse(functions, instanceName, "instanceName is NULL or empty");
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) return refuse(functions, instanceName, "unknown fmuGUID");
    if (fmuType != fmi2CoSimulation) return refuse(functions, instanceName, "only Co-Simulation is provided");
    /* canNotUseMemoryManagementFunctions, as the Rust FMU declares: the callbacks may be NULL. */
    Instance *c = calloc(1, sizeof *c);
    if (!c) return refuse(functions, instanceName, "out of memory");
    c->logger = functions->logger;
    c->environment = functions->componentEnvironment;
    snprintf(c->name, sizeof c->name, "%s", instanceName);
    c->state = S_INSTANTIATED;
    c->parameters_dirty = 1;
    c->outputs_dirty = 1;
    model_defaults(&c->m);
    return c;
}

void FMI2(fmi2FreeInstance)(fmi2Component comp) {
    free(comp);
}

fmi2Status FMI2(fmi2SetupExperiment)(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                     fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    static const char F[] = "fmi2SetupExperiment";
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, F, S_INSTANTIATED)) return fmi2Error;
    if (toleranceDefined && !(tolerance > 0 && isfinite(tolerance)))
        return fail(c, fmi2Error, F, "tolerance = %g must be positive and finite", tolerance);
    if (!isfinite(startTime)) return fail(c, fmi2Error, F, "startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime && isfinite(stopTime)))
        return fail(c, fmi2Error, F, "stopTime = %g must be finite and not before startTime = %g", stopTime, startTime);
    c->time = startTime;
    c->stop_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    c->outputs_dirty = 1;
    return fmi2OK;
}

fmi2Status FMI2(fmi2EnterInitializationMode)(fmi2Component comp) {
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, "fmi2EnterInitializationMode", S_INSTANTIATED)) return fmi2Error;
    c->state = S_INITIALIZATION_MODE;
    return fmi2OK;
}

fmi2Status FMI2(fmi2ExitInitializationMode)(fmi2Component comp) {
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, "fmi2ExitInitializationMode", S_INITIALIZATION_MODE)) return fmi2Error;
    refresh(c);
    model_exit_initialization(&c->m, c->time);
    c->outputs_dirty = 0;
    c->state = S_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status FMI2(fmi2GetReal)(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    static const char F[] = "fmi2GetReal";
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, F, MASK_GET)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(c, fmi2Error, F, "vr or value is NULL");
    refresh(c);
    for (size_t i = 0; i < nvr; i++)
        if (model_get(&c->m, vr[i], &value[i]) != VR_OK)
            return fail(c, fmi2Error, F, "unknown value reference %u", vr[i]);
    return fmi2OK;
}

fmi2Status FMI2(fmi2SetReal)(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    static const char F[] = "fmi2SetReal";
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, F, MASK_SET)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(c, fmi2Error, F, "vr or value is NULL");
    const int stepping = c->state == S_STEP_COMPLETE;
    int touches_parameters = 0;
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < nvr; i++) {
        if (!isfinite(value[i])) {
            status = fail(c, fmi2Error, F, "value reference %u: %g is not a finite number", vr[i], value[i]);
            break;
        }
        const int r = model_set(&c->m, vr[i], value[i], stepping, &touches_parameters);
        if (r != VR_OK) {
            status = r == VR_UNKNOWN ? fail(c, fmi2Error, F, "unknown value reference %u", vr[i])
                                     : fail(c, fmi2Error, F, "value reference %u cannot be set in state %s", vr[i], state_name(c->state));
            break;
        }
    }
    /* Values before a refused one are written: what was written must be seen by the model. */
    c->parameters_dirty |= touches_parameters;
    c->outputs_dirty = 1;
    return status;
}

fmi2Status FMI2(fmi2DoStep)(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    static const char F[] = "fmi2DoStep";
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (!allowed(c, F, S_STEP_COMPLETE)) return fmi2Error;
    if (!(h > 0 && isfinite(h))) return fail(c, fmi2Error, F, "communicationStepSize = %g must be positive and finite", h);
    if (!isfinite(t)) return fail(c, fmi2Error, F, "currentCommunicationPoint = %g is not finite", t);
    const double end = t + h;
    if (!(isfinite(end) && end > t)) return fail(c, fmi2Error, F, "%g + %g: the step would not advance time", t, h);
    /* Communication points accumulate rounding in the master; accept that, not more. */
    const double at = fabs(t), scale = at > h ? (at > 1.0 ? at : 1.0) : (h > 1.0 ? h : 1.0);
    const double slack = 1e-9 * scale;
    if (!(fabs(t - c->time) <= slack))
        return fail(c, fmi2Error, F, "currentCommunicationPoint = %g does not match the instance's time %g", t, c->time);
    if (c->stop_defined && end > c->stop_time + slack)
        return fail(c, fmi2Error, F, "step to %g goes past the stop time %g", end, c->stop_time);
    refresh(c);
    char msg[200];
    if (model_do_step(&c->m, t, h, msg, sizeof msg)) {
        c->state = S_STEP_FAILED;
        return fail(c, fmi2Discard, F, "%s; values are those of t = %g", msg, c->time);
    }
    c->time = end;
    c->outputs_dirty = 1;
    return fmi2OK;
}
