/* QuantizedAdaptiveController in plain C: the Co-Simulation algorithm of
 * crates/aero-models/src/controller.rs with its defaults and value references. At a communication point
 * (whenever inputs or time changed and a value is needed) it samples: reference, backstepping
 * (9)-(23), quantizer (8) and τ of (24)-(27); fmi2DoStep advances the estimates by the clamped
 * Euler step of the held τ and the integrals (46)-(47). The projected rates (the der(...)
 * variables) are computed only when read, as the Rust instance does. Every expression keeps
 * the Rust code's order of operations, so that the two agree to the bit. */
#include <stdio.h>
#include <string.h>

#include "fmi2_types.h"

#define MODEL_PREFIX c_controller_
#define MODEL_GUID "{aero-fmu-bench-c-QuantizedAdaptiveController}"

#define PI 3.14159265358979323846

typedef struct {
    double x[4];             /* 0-3: measured pitch, yaw, pitch_rate, yaw_rate */
    double ref_ext[6];       /* 4-9 */
    double u[2];             /* 10-11: q(u), eq. (8) */
    double u_unquantized[2]; /* 12-13: u, eq. (19) */
    double d[2];             /* 14-15: eq. (39) */
    double z[4];             /* 16-19: eqs. (9)-(12) */
    double z_norm;           /* 20 */
    double mu;               /* 21: eq. (45) */
    double hat[9];           /* 22-30: θ̂1 (3), θ̂2 (2), β̂1 (2), β̂2 (2) */
    double det_b_hat;        /* 31 */
    double ref[6];           /* 32-37 */
    double z_track, u_total; /* 38-39: eqs. (46), (47) */
    double c[4];             /* 40-43 */
    double gamma[9];         /* 44-52 */
    double l[2], u0[2];      /* 53-56 */
    double lambda;           /* 57 */
    double ref_gen[6];       /* 58-63: amplitude, frequency, offset; pitch then yaw */
    /* 64, 65, Boolean: they keep their start values (the baseline has no fmi2SetBoolean), but
     * the law reads them at run time as the Rust model does. */
    int external_reference, phi2_printed;
    double hat0[9], hat_min[9], hat_max[9]; /* 66-92 */
    double det_b_min;        /* 93 */
    /* 94-96 act in Model Exchange only; Co-Simulation keeps them as variables. */
    double sample_period, hysteresis, max_event_rate;
    double der[11];          /* 97-107: the projected rates of the estimates, then (46), (47) */
    int derivatives_stale;   /* der[] predates the last sample or step */
    int initialized;
    double tau[9];           /* τ of (24)-(27) at the last sample, before Γ and projection */
} Model;

#define VARIABLES(X)                                                                              \
    A4(X, 0, x, INPUT) A6(X, 4, ref_ext, INPUT)                                                   \
    A2(X, 10, u, CALC) A2(X, 12, u_unquantized, CALC) A2(X, 14, d, CALC) A4(X, 16, z, CALC)       \
    X(20, z_norm, CALC) X(21, mu, CALC) A9(X, 22, hat, CALC) X(31, det_b_hat, CALC)              \
    A6(X, 32, ref, CALC) X(38, z_track, CALC) X(39, u_total, CALC)                                \
    A4(X, 40, c, PARAM) A9(X, 44, gamma, PARAM) A2(X, 53, l, PARAM) A2(X, 55, u0, PARAM)          \
    X(57, lambda, PARAM) A6(X, 58, ref_gen, PARAM)                                                \
    A9(X, 66, hat0, PARAM) A9(X, 75, hat_min, PARAM) A9(X, 84, hat_max, PARAM)                    \
    X(93, det_b_min, PARAM) X(94, sample_period, PARAM) X(95, hysteresis, PARAM)                  \
    X(96, max_event_rate, PARAM)
/* 97-107, computed when read. */
#define DERIVATIVES(X) A9(X, 97, der, CALC) X(106, der[9], CALC) X(107, der[10], CALC)
#define GET_DERIVATIVE_CASE(vr, field, kind) \
    case vr:                                 \
        if (m->derivatives_stale) rates(m);  \
        *value = m->field;                   \
        return VR_OK;

/* Initial estimates of Section IV; β̂2(0) is the row vector [−β̂2,1, β̂2,2] of eq. (23). */
static const double HAT0_DEFAULT[9] = { 0.322, 1.8436, 0.0007, 0.4374, 0.0014, 0.0506, 0.0506, -0.0645, 0.0810 };

static void model_defaults(Model *m) {
    *m = (Model){
        .c = { 6.0, 6.0, 3.0, 3.0 },
        .gamma = { 1.0, 1.0, 1.0, 1.0, 1.0, 0.01, 0.01, 0.01, 0.01 },
        .lambda = 0.999,
        .ref_gen = { 40.0 * PI / 180.0, 0.05, 0.0, 0.0, 0.05, 0.0 },
        .det_b_min = 1e-9,
        .sample_period = 1e-3,
        .hysteresis = 0.01,
        .max_event_rate = 1e5,
    };
    for (int i = 0; i < 9; i++) {
        const double x = HAT0_DEFAULT[i];
        m->hat0[i] = x;
        /* 0.1x to 10x of the initial estimate, sign-aware */
        m->hat_min[i] = x > 0.0 ? 0.1 * x : 10.0 * x;
        m->hat_max[i] = x > 0.0 ? 10.0 * x : 0.1 * x;
    }
}

/* Uniform quantizer, eq. (8). */
static double quantize(double u, double l, double u0) {
    if (l == 0.0) return u;
    const double a = fabs(u);
    if (a < u0 + 0.5 * l) return 0.0;
    const double i = floor((a - u0) / l + 0.5);
    return copysign(u0 + i * l, u);
}

/* Largest quantization error δ_k of eq. (40). */
static double delta(double l, double u0) {
    if (l == 0.0) return 0.0;
    const double a = u0 + 0.5 * l, b = 0.5 * l;
    return a < b ? b : a;
}

/* The box of estimate i: max with the lower bound, then min with the upper, as the Rust code
 * orders them (the bounds are finite: fmi2SetReal refuses others). */
static double project(const Model *m, int i, double x) {
    const double above = x < m->hat_min[i] ? m->hat_min[i] : x;
    return above > m->hat_max[i] ? m->hat_max[i] : above;
}

/* det B̂ with B̂ = [β̂1; β̂2] (eq. 20) and β̂2 = [−β̂2,1, β̂2,2] (eq. 23). */
static double det_b(const double hat[9]) {
    return hat[5] * hat[8] - hat[6] * hat[7];
}

/* Eq. (45) with β = β̂(0), as the paper does for Fig. 8. */
static double mu(const Model *m) {
    const double d0 = delta(m->l[0], m->u0[0]), d1 = delta(m->l[1], m->u0[1]);
    const double *b = m->hat0;
    const double n1 = hypot(b[5] * d0, b[6] * d1);
    const double n2 = hypot(b[7] * d0, b[8] * d1);
    double c0 = INFINITY;
    for (int k = 0; k < 4; k++) c0 = m->c[k] < c0 ? m->c[k] : c0;
    return hypot(n1, n2) / (m->lambda * c0);
}

static void reference(const Model *m, double t, double r[6]) {
    if (m->external_reference) {
        memcpy(r, m->ref_ext, 6 * sizeof *r);
        return;
    }
    const double w[2] = { 2.0 * PI * m->ref_gen[1], 2.0 * PI * m->ref_gen[4] };
    double s[2], c[2];
    s[0] = sin(w[0] * t);
    c[0] = cos(w[0] * t);
    /* Both axes run at the same frequency by default: one sincos serves both, as in Rust. */
    if (w[1] == w[0]) {
        s[1] = s[0];
        c[1] = c[0];
    } else {
        s[1] = sin(w[1] * t);
        c[1] = cos(w[1] * t);
    }
    for (int k = 0; k < 2; k++) {
        const double a = m->ref_gen[3 * k], o = m->ref_gen[3 * k + 2];
        r[3 * k] = o + a * s[k];
        r[3 * k + 1] = a * w[k] * c[k];
        r[3 * k + 2] = -a * w[k] * w[k] * s[k];
    }
}

/* The control law at t from the current inputs and estimates: z (9)-(14), u (19)-(23),
 * q(u) (8) and τ of (24)-(27). */
static void sample(Model *m, double t) {
    /* r and τ are written straight into the instance: built in a local array and copied, GCC's
     * -O2 copies them as 16-byte pairs right after their 8-byte stores, a store-forwarding
     * stall that cost 20 ns per sample. */
    const double *x = m->x, *r = m->ref;
    double hat[9];
    reference(m, t, m->ref);
    for (int i = 0; i < 9; i++) hat[i] = project(m, i, m->hat[i]);
    const double c1 = m->c[0], c2 = m->c[1], c3 = m->c[2], c4 = m->c[3];
    const double z1 = x[0] - r[0];          /* (9) */
    const double z2 = x[1] - r[3];          /* (10) */
    const double z3 = x[2] + c1 * z1 - r[1]; /* (11) with alpha1 = -c1 z1 (13) */
    const double z4 = x[3] + c2 * z2 - r[4]; /* (12) with alpha2 = -c2 z2 (14) */
    const double s = sin(x[0]), co = cos(x[0]); /* regressors, eq. (4) */
    const double coriolis = m->phi2_printed ? x[1] : x[2];
    const double phi1[3] = { -x[2], -s, x[3] * x[3] * co * s };
    const double phi2[2] = { -x[3], -coriolis * x[3] * co * s };
    const double phi1_theta = phi1[0] * hat[0] + phi1[1] * hat[1] + phi1[2] * hat[2];
    const double phi2_theta = phi2[0] * hat[3] + phi2[1] * hat[4];
    const double ub1 = -z1 - phi1_theta - c3 * z3 - c1 * (x[2] - r[1]) + r[2]; /* (21) */
    const double ub2 = -z2 - phi2_theta - c4 * z4 - c2 * (x[3] - r[4]) + r[5]; /* (22) */
    const double det = det_b(hat);
    const double u1 = (hat[8] * ub1 - hat[6] * ub2) / det; /* (19) */
    const double u2 = (-hat[7] * ub1 + hat[5] * ub2) / det;
    const double q1 = quantize(u1, m->l[0], m->u0[0]), q2 = quantize(u2, m->l[1], m->u0[1]);
    m->z[0] = z1;
    m->z[1] = z2;
    m->z[2] = z3;
    m->z[3] = z4;
    m->z_norm = sqrt(z1 * z1 + z2 * z2 + z3 * z3 + z4 * z4);
    m->u_unquantized[0] = u1;
    m->u_unquantized[1] = u2;
    m->u[0] = q1;
    m->u[1] = q2;
    m->d[0] = q1 - u1; /* (39) */
    m->d[1] = q2 - u2;
    m->det_b_hat = det;
    m->tau[0] = phi1[0] * z3; /* (24) */
    m->tau[1] = phi1[1] * z3;
    m->tau[2] = phi1[2] * z3;
    m->tau[3] = phi2[0] * z4; /* (25) */
    m->tau[4] = phi2[1] * z4;
    m->tau[5] = u1 * z3;      /* (26) */
    m->tau[6] = u2 * z3;
    m->tau[7] = u1 * z4;      /* (27) */
    m->tau[8] = u2 * z4;
    m->derivatives_stale = 1;
}

/* The integrands of z_track (46) and u_total (47, of the applied voltages q(u)) at the last
 * sample. */
static double z_track_rate(const Model *m) {
    return m->z[0] * m->z[0] + m->z[1] * m->z[1];
}

static double u_total_rate(const Model *m) {
    return m->u[0] * m->u[0] + m->u[1] * m->u[1];
}

/* Proj{Γτ} element-wise on the box, and the integrands of (46) and (47). */
static void rates(Model *m) {
    for (int i = 0; i < 9; i++) {
        const double rate = m->gamma[i] * m->tau[i], x = m->hat[i];
        const int blocked = (x <= m->hat_min[i] && rate < 0.0) || (x >= m->hat_max[i] && rate > 0.0);
        m->der[i] = blocked ? 0.0 : rate;
    }
    m->der[9] = z_track_rate(m);
    m->der[10] = u_total_rate(m);
    m->derivatives_stale = 0;
}

static void model_update_parameters(Model *m) {
    if (!m->initialized) {
        memcpy(m->hat, m->hat0, sizeof m->hat);
        m->z_track = 0.0;
        m->u_total = 0.0;
    }
    m->mu = mu(m);
    m->derivatives_stale = 1;
}

static void model_update_outputs(Model *m, double t) {
    sample(m, t);
}

static void model_exit_initialization(Model *m, double t) {
    (void)t;
    m->initialized = 1;
}

/* With τ constant over the step, the projected flow is exactly the clamped Euler step. */
static int model_do_step(Model *m, double t, double h, char *msg, size_t n) {
    double hat[9];
    for (int i = 0; i < 9; i++) hat[i] = project(m, i, project(m, i, m->hat[i]) + h * m->gamma[i] * m->tau[i]);
    const double det = det_b(hat);
    if (!(det >= m->det_b_min)) {
        snprintf(msg, n, "det(B_hat) would fall to %e at t = %g, below det_B_min = %e", det, t + h, m->det_b_min);
        return 1;
    }
    const double z_track = m->z_track + h * z_track_rate(m); /* (46) */
    const double u_total = m->u_total + h * u_total_rate(m); /* (47) */
    if (!(isfinite(z_track) && isfinite(u_total))) {
        snprintf(msg, n, "metrics became non-finite at t = %g", t + h);
        return 1;
    }
    memcpy(m->hat, hat, sizeof hat);
    m->z_track = z_track;
    m->u_total = u_total;
    m->derivatives_stale = 1;
    return 0;
}

static int model_get(Model *m, fmi2ValueReference vr, double *value) {
    switch (vr) {
        VARIABLES(GET_CASE)
        DERIVATIVES(GET_DERIVATIVE_CASE)
    default: return VR_UNKNOWN;
    }
}

static int model_set(Model *m, fmi2ValueReference vr, double value, int stepping, int *touches_parameters) {
    switch (vr) {
        VARIABLES(SET_CASE)
        DERIVATIVES(SET_CASE)
    default: return VR_UNKNOWN;
    }
}

#include "fmi2_cs.h"
