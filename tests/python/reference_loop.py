"""Independent reference of the paper's closed loop, written from the paper alone.

It shares no code with the Rust FMUs: the plant (eqs. 3-7), the controller (eqs. 8-27 with a
box projection) and the metrics (eqs. 45-47) are re-derived here in plain Python so that the
FMU results can be checked against something that was not written by the same hand twice.

Semantics are those of a sampled-data loop, as the co-simulation runs it: at each t_k the
controller samples x(t_k) and r(t_k), applies q(u(t_k)) over [t_k, t_k+h], and integrates its
estimates and the metrics with those held values. The plant is integrated with classical RK4
using `substeps` steps per sample (error far below 1e-9 rad at h = 1 ms).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

G = 9.81
M = 1.07


def physical_defaults() -> dict:
    """The physical set that reproduces the paper's initial estimates."""
    l_cm = 0.0007 * G / 1.8436
    j = M * l_cm**2 / 0.0007
    return dict(
        m=M, g=G, l_cm=l_cm, I_p=j - M * l_cm**2, I_y=j,
        D_Vp=0.322 * j, D_Vy=0.4374 * j,
        K_pp=0.0506 * j, K_py=0.0506 * j, K_yp=0.0645 * j, K_yy=0.081 * j,
    )


def plant_coefficients(p: dict) -> tuple:
    """theta1, theta2 (eq. 5) and beta (eqs. 6-7) from the physical parameters."""
    jp = p["I_p"] + p["m"] * p["l_cm"] ** 2
    th1 = (p["D_Vp"] / jp, p["m"] * p["g"] * p["l_cm"] / jp, p["m"] * p["l_cm"] ** 2 / jp)
    th2 = (p["D_Vy"] / p["I_y"], 2 * p["m"] * p["l_cm"] ** 2 / p["I_y"])
    b = (p["K_pp"] / jp, p["K_py"] / jp, p["K_yp"] / p["I_y"], p["K_yy"] / p["I_y"])
    return th1, th2, b


def phi(x, printed_phi2=False):
    """Regressors of eq. (4); the derived Coriolis term x3*x4 unless printed_phi2."""
    x1, x2, x3, x4 = x
    s, c = math.sin(x1), math.cos(x1)
    phi1 = (-x3, -s, x4 * x4 * c * s)
    phi2 = (-x4, -(x2 if printed_phi2 else x3) * x4 * c * s)
    return phi1, phi2


def plant_rhs(x, v, coeffs, printed_phi2=False):
    th1, th2, b = coeffs
    p1, p2 = phi(x, printed_phi2)
    return (
        x[2],
        x[3],
        sum(a * t for a, t in zip(p1, th1)) + b[0] * v[0] + b[1] * v[1],
        sum(a * t for a, t in zip(p2, th2)) - b[2] * v[0] + b[3] * v[1],
    )


def rk4(x, v, h, coeffs, n, printed_phi2=False):
    dt = h / n
    for _ in range(n):
        k1 = plant_rhs(x, v, coeffs, printed_phi2)
        k2 = plant_rhs([a + 0.5 * dt * k for a, k in zip(x, k1)], v, coeffs, printed_phi2)
        k3 = plant_rhs([a + 0.5 * dt * k for a, k in zip(x, k2)], v, coeffs, printed_phi2)
        k4 = plant_rhs([a + dt * k for a, k in zip(x, k3)], v, coeffs, printed_phi2)
        x = [a + dt / 6 * (p + 2 * q + 2 * r + s) for a, p, q, r, s in zip(x, k1, k2, k3, k4)]
    return x


def quantize(u, l, u0=0.0):
    """Uniform quantizer, eq. (8); l = 0 passes u through."""
    if l == 0:
        return u
    a = abs(u)
    if a < u0 + l / 2:
        return 0.0
    i = math.floor((a - u0) / l + 0.5)
    return math.copysign(u0 + i * l, u)


@dataclass
class Scenario:
    """Section IV of the paper."""
    c: tuple = (6.0, 6.0, 3.0, 3.0)
    gamma1: tuple = (1.0, 1.0, 1.0)
    gamma2: tuple = (1.0, 1.0)
    gamma3: tuple = (0.01, 0.01)
    gamma4: tuple = (0.01, 0.01)
    theta1_0: tuple = (0.322, 1.8436, 0.0007)
    theta2_0: tuple = (0.4374, 0.0014)
    beta1_0: tuple = (0.0506, 0.0506)
    beta2_0: tuple = (-0.0645, 0.0810)   # the vector of eq. (23), [-b21, b22]
    l: tuple = (0.0, 0.0)
    u0: tuple = (0.0, 0.0)
    amp: float = math.radians(40.0)
    freq: float = 0.05
    lam: float = 0.999
    printed_phi2: bool = False
    plant: dict = field(default_factory=physical_defaults)


def box(lo_hi_of, v):
    return [min(max(a, lo), hi) for a, (lo, hi) in zip(v, lo_hi_of)]


def bounds(init):
    """0.1x to 10x of each initial estimate, sign-aware."""
    return [(min(0.1 * a, 10 * a), max(0.1 * a, 10 * a)) for a in init]


def mu_bound(s: Scenario) -> float:
    """Eq. (45) reading |beta_i| delta as ||(beta_i1 delta_1, beta_i2 delta_2)||_2, beta = beta_hat(0)."""
    delta = [max(u0 + l / 2, l / 2) for l, u0 in zip(s.l, s.u0)]      # eq. (40)
    n1 = math.hypot(s.beta1_0[0] * delta[0], s.beta1_0[1] * delta[1])
    n2 = math.hypot(s.beta2_0[0] * delta[0], s.beta2_0[1] * delta[1])
    return math.hypot(n1, n2) / (s.lam * min(s.c))


def simulate(s: Scenario, t_end=50.0, h=1e-3, substeps=1, record_every=1):
    coeffs = plant_coefficients(s.plant)
    c1, c2, c3, c4 = s.c
    th1, th2 = list(s.theta1_0), list(s.theta2_0)
    b1, b2 = list(s.beta1_0), list(s.beta2_0)
    bd_th1, bd_th2 = bounds(s.theta1_0), bounds(s.theta2_0)
    bd_b1, bd_b2 = bounds(s.beta1_0), bounds(s.beta2_0)
    x = [0.0, 0.0, 0.0, 0.0]
    w = 2 * math.pi * s.freq
    z_track = 0.0
    u_total = 0.0
    n = int(round(t_end / h))
    rows = []
    for k in range(n + 1):
        t = k * h
        r1, r1d, r1dd = s.amp * math.sin(w * t), s.amp * w * math.cos(w * t), -s.amp * w * w * math.sin(w * t)
        z1 = x[0] - r1                                   # (9)
        z2 = x[1]                                        # (10), yaw reference 0
        z3 = x[2] + c1 * z1 - r1d                        # (11), (13)
        z4 = x[3] + c2 * z2                              # (12), (14)
        p1, p2 = phi(x, s.printed_phi2)
        ub1 = -z1 - sum(a * b for a, b in zip(p1, th1)) - c3 * z3 - c1 * (x[2] - r1d) + r1dd   # (21)
        ub2 = -z2 - sum(a * b for a, b in zip(p2, th2)) - c4 * z4 - c2 * x[3]                 # (22)
        det = b1[0] * b2[1] - b1[1] * b2[0]
        u1 = (b2[1] * ub1 - b1[1] * ub2) / det            # (19), inverse of the 2x2 B_hat (20), (23)
        u2 = (-b2[0] * ub1 + b1[0] * ub2) / det
        q1, q2 = quantize(u1, s.l[0], s.u0[0]), quantize(u2, s.l[1], s.u0[1])
        zn = math.sqrt(z1 * z1 + z2 * z2 + z3 * z3 + z4 * z4)
        if k % record_every == 0:
            rows.append((t, x[0], x[1], x[2], x[3], r1, u1, u2, q1, q2, zn, z_track, u_total))
        if k == n:
            break
        # eqs. (24)-(27), held over the step; Proj is the box clamp
        th1 = box(bd_th1, [a + h * g * f * z3 for a, g, f in zip(th1, s.gamma1, p1)])
        th2 = box(bd_th2, [a + h * g * f * z4 for a, g, f in zip(th2, s.gamma2, p2)])
        b1 = box(bd_b1, [a + h * g * f * z3 for a, g, f in zip(b1, s.gamma3, (u1, u2))])
        b2 = box(bd_b2, [a + h * g * f * z4 for a, g, f in zip(b2, s.gamma4, (u1, u2))])
        z_track += h * (z1 * z1 + z2 * z2)               # (46)
        u_total += h * (q1 * q1 + q2 * q2)               # (47), voltages applied
        x = rk4(x, (q1, q2), h, coeffs, substeps, s.printed_phi2)
    cols = ("time", "pitch", "yaw", "pitch_rate", "yaw_rate", "pitch_ref", "u1_unquantized",
            "u2_unquantized", "u1", "u2", "z_norm", "z_track", "u_total")
    return dict(columns=cols, rows=rows, final_state=x, z_track=z_track, u_total=u_total,
                estimates=(th1, th2, b1, b2), mu=mu_bound(s))


if __name__ == "__main__":
    import sys
    import time
    for l in [float(a) for a in (sys.argv[1:] or ["0", "0.1", "0.5", "1", "1.5"])]:
        t0 = time.time()
        r = simulate(Scenario(l=(l, l)), record_every=100)
        late = [row for row in r["rows"] if row[0] >= 10]
        pe = max(abs(row[1] - row[5]) for row in late)
        ye = max(abs(row[2]) for row in late)
        zmax5 = max(row[10] for row in r["rows"] if row[0] >= 5)
        print(f"l={l}: z_track={r['z_track']:.6f} u_total={r['u_total']:.2f} "
              f"max|e_pitch|={math.degrees(pe):.4f}deg max|yaw|={math.degrees(ye):.5f}deg "
              f"max z(t>=5)={zmax5:.4f} mu={r['mu']:.4f} ({time.time()-t0:.1f}s)")
