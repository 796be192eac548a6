/* Helicopter2DOF in plain C: eqs. (3)-(7) of the paper with the defaults of
 * crates/aero-models/src/helicopter.rs and the same value references, one classical RK4 step per
 * fmi2DoStep (the C peer the issue measured integrates so). */
#include <stdio.h>
#include <string.h>

#include "fmi2_types.h"

#define MODEL_PREFIX c_plant_
#define MODEL_GUID "{aero-fmu-bench-c-Helicopter2DOF}"

/* The physical set that reproduces the paper's initial estimates exactly (see helicopter.rs). */
#define G_DEFAULT 9.81
#define M_DEFAULT 1.07
#define L_CM_DEFAULT (0.0007 * G_DEFAULT / 1.8436)
#define J_DEFAULT (M_DEFAULT * L_CM_DEFAULT * L_CM_DEFAULT / 0.0007)

typedef struct {
    double u[2];   /* 0-1: q(u1), q(u2) */
    double x[4];   /* 2-5: pitch, yaw, pitch_rate, yaw_rate */
    double m, g, l_cm, i_p, i_y, d_vp, d_vy, k_pp, k_py, k_yp, k_yy; /* 6-16 */
    /* 17, Boolean: keeps its start value (the baseline has no fmi2SetBoolean), but the
     * equations read it at run time as the Rust model does. */
    int phi2_printed;
    double solver_tolerance; /* 18: the Rust integrator's; RK4 has none, the variable stays */
    double theta1[3], theta2[2], beta[2][2]; /* 19-27, eqs. (5)-(7) */
} Model;

#define VARIABLES(X)                                                                              \
    X(0, u[0], INPUT) X(1, u[1], INPUT)                                                           \
    X(2, x[0], STATE) X(3, x[1], STATE) X(4, x[2], STATE) X(5, x[3], STATE)                       \
    X(6, m, PARAM) X(7, g, PARAM) X(8, l_cm, PARAM) X(9, i_p, PARAM) X(10, i_y, PARAM)            \
    X(11, d_vp, PARAM) X(12, d_vy, PARAM) X(13, k_pp, PARAM) X(14, k_py, PARAM)                   \
    X(15, k_yp, PARAM) X(16, k_yy, PARAM) X(18, solver_tolerance, PARAM)                          \
    X(19, theta1[0], CALC) X(20, theta1[1], CALC) X(21, theta1[2], CALC)                          \
    X(22, theta2[0], CALC) X(23, theta2[1], CALC)                                                 \
    X(24, beta[0][0], CALC) X(25, beta[0][1], CALC) X(26, beta[1][0], CALC) X(27, beta[1][1], CALC)
/* 28-31 are the state derivatives, computed when read. */
#define DER_FIRST 28

static void model_defaults(Model *m) {
    const double j = J_DEFAULT;
    *m = (Model){
        .g = G_DEFAULT, .m = M_DEFAULT, .l_cm = L_CM_DEFAULT,
        .i_p = j - M_DEFAULT * L_CM_DEFAULT * L_CM_DEFAULT, .i_y = j,
        .d_vp = 0.322 * j, .d_vy = 0.4374 * j,
        .k_pp = 0.0506 * j, .k_py = 0.0506 * j, .k_yp = 0.0645 * j, .k_yy = 0.081 * j,
        .solver_tolerance = 1e-10,
    };
}

static void model_update_parameters(Model *m) {
    const double l = m->l_cm, jp = m->i_p + m->m * l * l, iy = m->i_y;
    m->theta1[0] = m->d_vp / jp;         /* (5) */
    m->theta1[1] = m->m * m->g * l / jp; /* (5) */
    m->theta1[2] = m->m * l * l / jp;    /* (5) */
    m->theta2[0] = m->d_vy / iy;         /* (5) */
    m->theta2[1] = 2.0 * m->m * l * l / iy; /* (5) */
    m->beta[0][0] = m->k_pp / jp;        /* (6) */
    m->beta[0][1] = m->k_py / jp;        /* (6) */
    m->beta[1][0] = m->k_yp / iy;        /* (7) */
    m->beta[1][1] = m->k_yy / iy;        /* (7) */
}

/* dx/dt of eq. (3) with the regressors of eq. (4). Inline: as a call, its slopes go through
 * memory as 8-byte stores that GCC's -O2 vectorizer reloads as 16-byte pairs, a store-forwarding
 * stall that cost 35 ns per step (119 instead of 85 ns on the EPYC where this was measured). */
static inline void rhs(const Model *m, const double x[4], double dx[4]) {
    const double s = sin(x[0]), c = cos(x[0]);
    const double coriolis = m->phi2_printed ? x[1] : x[2];
    const double phi1[3] = { -x[2], -s, x[3] * x[3] * c * s };
    const double phi2[2] = { -x[3], -coriolis * x[3] * c * s };
    dx[0] = x[2];
    dx[1] = x[3];
    dx[2] = phi1[0] * m->theta1[0] + phi1[1] * m->theta1[1] + phi1[2] * m->theta1[2]
          + m->beta[0][0] * m->u[0] + m->beta[0][1] * m->u[1];
    dx[3] = phi2[0] * m->theta2[0] + phi2[1] * m->theta2[1]
          - m->beta[1][0] * m->u[0] + m->beta[1][1] * m->u[1];
}

static void model_update_outputs(Model *m, double t) {
    /* The outputs are the states themselves. */
    (void)m;
    (void)t;
}

static void model_exit_initialization(Model *m, double t) {
    /* RK4 carries nothing from one step to the next. */
    (void)m;
    (void)t;
}

static int model_do_step(Model *m, double t, double h, char *msg, size_t n) {
    double k1[4], k2[4], k3[4], k4[4], y[4], next[4];
    rhs(m, m->x, k1);
    for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * h * k1[i];
    rhs(m, y, k2);
    for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * h * k2[i];
    rhs(m, y, k3);
    for (int i = 0; i < 4; i++) y[i] = m->x[i] + h * k3[i];
    rhs(m, y, k4);
    for (int i = 0; i < 4; i++) {
        next[i] = m->x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (!isfinite(next[i])) {
            snprintf(msg, n, "the state became non-finite at t = %g", t + h);
            return 1;
        }
    }
    memcpy(m->x, next, sizeof next);
    return 0;
}

static int model_get(const Model *m, fmi2ValueReference vr, double *value) {
    switch (vr) {
        VARIABLES(GET_CASE)
    case DER_FIRST: case DER_FIRST + 1: case DER_FIRST + 2: case DER_FIRST + 3: {
        double dx[4];
        rhs(m, m->x, dx);
        *value = dx[vr - DER_FIRST];
        return VR_OK;
    }
    default: return VR_UNKNOWN;
    }
}

static int model_set(Model *m, fmi2ValueReference vr, double value, int stepping, int *touches_parameters) {
    switch (vr) {
        VARIABLES(SET_CASE)
    case DER_FIRST: case DER_FIRST + 1: case DER_FIRST + 2: case DER_FIRST + 3: return VR_NOT_SETTABLE;
    default: return VR_UNKNOWN;
    }
}

#include "fmi2_cs.h"
