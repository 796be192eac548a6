/* The FMI 2.0 C types the baselines need, declared from the standard's text (as the reference
 * harness does) so that the baselines share no header with the Rust library they are measured
 * against. Included first by each model; fmi2_cs.h, included last, supplies the functions. */
#ifndef AERO_BENCH_FMI2_TYPES_H
#define AERO_BENCH_FMI2_TYPES_H

#include <math.h>
#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    const fmi2CallbackLogger logger;
    void *(*const allocateMemory)(size_t, size_t);
    void (*const freeMemory)(void *);
    void (*const stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* What model_get / model_set report about a value reference. */
enum { VR_OK = 0, VR_UNKNOWN = 1, VR_NOT_SETTABLE = 2 };

/* Variable kinds of the tables (FMI 2.0 §2.2.7): inputs may be set in every state that allows
 * fmi2SetReal; parameters and states with initial="exact" only before initialization ends;
 * outputs, calculated parameters and locals never. */
#define SETTABLE_INPUT(stepping) 1
#define SETTABLE_PARAM(stepping) (!(stepping))
#define SETTABLE_STATE(stepping) (!(stepping))
#define SETTABLE_CALC(stepping) 0
#define IS_PARAM_INPUT 0
#define IS_PARAM_PARAM 1
#define IS_PARAM_STATE 0
#define IS_PARAM_CALC 0

/* Switch cases generated from a model's table X(vr, field, kind). */
#define GET_CASE(vr, field, kind) case vr: *value = m->field; return VR_OK;
#define SET_CASE(vr, field, kind)                    \
    case vr:                                         \
        if (!SETTABLE_##kind(stepping)) return VR_NOT_SETTABLE; \
        m->field = value;                            \
        *touches_parameters |= IS_PARAM_##kind;      \
        return VR_OK;

/* Table rows for a field that is an array of consecutive value references. */
#define A2(X, vr, f, k) X(vr, f[0], k) X((vr) + 1, f[1], k)
#define A4(X, vr, f, k) A2(X, vr, f, k) X((vr) + 2, f[2], k) X((vr) + 3, f[3], k)
#define A6(X, vr, f, k) A4(X, vr, f, k) X((vr) + 4, f[4], k) X((vr) + 5, f[5], k)
#define A9(X, vr, f, k) A6(X, vr, f, k) X((vr) + 6, f[6], k) X((vr) + 7, f[7], k) X((vr) + 8, f[8], k)

#endif
