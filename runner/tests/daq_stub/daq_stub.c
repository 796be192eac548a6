/* A stand-in AeroDAQ for the runner's 3-FMU loop tests: an FMI 2.0 Co-Simulation FMU with the
 * interface the runner uses of the real AeroDAQ.fmu (crates/aero-models/src/daq.rs), inputs
 * pitch, yaw, pitch_rate, yaw_rate, u1_cmd, u2_cmd and outputs pitch_meas, yaw_meas,
 * pitch_rate_meas, yaw_rate_meas, u1, u2 (direct feedthrough), and parameters of its own that
 * the real one lacks: each direction of the exchange can be changed alone, and a step can be
 * made to fail at a chosen time. With the default parameters it passes every value through
 * unchanged, so the 3-FMU loop must give the 2-FMU loop's bits:
 *   gain     (1)   u_i = gain * u_i_cmd
 *   offset   (0)   pitch_meas = pitch + offset (added only when non-zero: -0 + 0 would be +0)
 *   fail_at  (-1)  fmi2DoStep returns fmi2Discard from t >= fail_at when fail_at >= 0
 * Only what the runner calls is implemented. Compiled by runner/tests/batch.rs. */
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef int fmi2Status;
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;

enum { PITCH, YAW, PITCH_RATE, YAW_RATE, U1_CMD, U2_CMD, PITCH_MEAS, YAW_MEAS, PITCH_RATE_MEAS,
       YAW_RATE_MEAS, U1, U2, GAIN, OFFSET, FAIL_AT, N_VARS };

typedef struct { double v[N_VARS]; } Daq;

static void outputs(Daq *d) {
    for (int i = 0; i < 4; i++) d->v[PITCH_MEAS + i] = d->v[PITCH + i];
    if (d->v[OFFSET] != 0.0) d->v[PITCH_MEAS] = d->v[PITCH] + d->v[OFFSET];
    d->v[U1] = d->v[GAIN] == 1.0 ? d->v[U1_CMD] : d->v[GAIN] * d->v[U1_CMD];
    d->v[U2] = d->v[GAIN] == 1.0 ? d->v[U2_CMD] : d->v[GAIN] * d->v[U2_CMD];
}

const char *fmi2GetVersion(void) { return "2.0"; }
const char *fmi2GetTypesPlatform(void) { return "default"; }

fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *res,
                              const void *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name; (void)type; (void)res; (void)callbacks; (void)visible; (void)logging;
    if (strcmp(guid, "{aero-daq-stub}") != 0) return NULL;
    Daq *d = calloc(1, sizeof *d);
    if (d) { d->v[GAIN] = 1.0; d->v[FAIL_AT] = -1.0; }
    return d;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, double b, double t, fmi2Boolean e, double f) {
    (void)c; (void)a; (void)b; (void)t; (void)e; (void)f; return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { outputs(c); return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, double *x) {
    Daq *d = c;
    outputs(d);
    for (size_t i = 0; i < n; i++) { if (vr[i] >= N_VARS) return 3; x[i] = d->v[vr[i]]; }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const double *x) {
    Daq *d = c;
    for (size_t i = 0; i < n; i++) { if (vr[i] >= N_VARS || (vr[i] >= PITCH_MEAS && vr[i] <= U2)) return 3; d->v[vr[i]] = x[i]; }
    return 0;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *x) {
    (void)c; (void)vr; (void)x; return n ? 3 : 0;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *x) {
    (void)c; (void)vr; (void)x; return n ? 3 : 0;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const char *const *x) {
    (void)c; (void)vr; (void)x; return n ? 3 : 0;
}
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, fmi2Boolean no_rollback) {
    Daq *d = c;
    (void)h; (void)no_rollback;
    if (d->v[FAIL_AT] >= 0.0 && t >= d->v[FAIL_AT]) return 2; /* fmi2Discard */
    return 0;
}
