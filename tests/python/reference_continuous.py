"""Independent continuous-time reference of the paper's closed loop without quantization.

Written from the paper alone and sharing no code with the Rust FMUs: the plant (eqs. 3-7) and
the controller (eqs. 9-27) with a continuous control law u(t) (eq. 19, l = 0 so q(u) = u), the
adaptive laws (24)-(27) with an element-wise box projection, and the metrics (46)-(47) as two
more states, z_track' = z1^2 + z2^2 and u_total' = u1^2 + u2^2. The closed loop is one ODE of
4 + 11 states integrated by scipy's DOP853 at rtol = 1e-12.

This is the continuous-time limit of reference_loop.py's sampled-data loop (same Scenario, same
physical defaults, same box 0.1x..10x of the initial estimate, sign-aware); a Model Exchange run
of the controller in its continuous mode (sample_period = 0) with l = 0 must reproduce it.

Projection: the continuous form of reference_loop's clamp. An estimate on or beyond a bound
whose rate points outwards does not move (rate 0), and the control law uses the estimates
clamped to the box. Whether the box becomes active is reported (`box_active`), because an
active box makes the right-hand side discontinuous and the comparison less sharp.
"""
from __future__ import annotations

import math

from scipy.integrate import solve_ivp

from reference_loop import Scenario, bounds, phi, plant_coefficients, plant_rhs

STATE_NAMES = ("pitch", "yaw", "pitch_rate", "yaw_rate",
               "theta1_hat_1", "theta1_hat_2", "theta1_hat_3", "theta2_hat_1", "theta2_hat_2",
               "beta1_hat_1", "beta1_hat_2", "beta2_hat_1", "beta2_hat_2", "z_track", "u_total")


class ContinuousLoop:
    """Right-hand side of the 15-state closed loop for a Scenario with l = 0."""

    def __init__(self, s: Scenario):
        if any(s.l):
            raise ValueError("the continuous reference is for l = 0 (no quantization)")
        self.s = s
        self.coeffs = plant_coefficients(s.plant)
        self.gamma = list(s.gamma1) + list(s.gamma2) + list(s.gamma3) + list(s.gamma4)
        self.box = bounds(s.theta1_0) + bounds(s.theta2_0) + bounds(s.beta1_0) + bounds(s.beta2_0)
        self.w = 2 * math.pi * s.freq
        self.box_hits = 0        # evaluations with a blocked rate or a clamped estimate

    def initial_state(self, x0=(0.0, 0.0, 0.0, 0.0)) -> list:
        s = self.s
        return (list(x0) + list(s.theta1_0) + list(s.theta2_0) + list(s.beta1_0)
                + list(s.beta2_0) + [0.0, 0.0])

    def control(self, t, state):
        """z (9)-(14), u (19)-(23) and the estimate rates before projection."""
        s = self.s
        c1, c2, c3, c4 = s.c
        x = state[:4]
        hat = [min(max(v, lo), hi) for v, (lo, hi) in zip(state[4:13], self.box)]
        if hat != list(state[4:13]):
            self.box_hits += 1
        th1, th2, b1, b2 = hat[0:3], hat[3:5], hat[5:7], hat[7:9]
        wt = self.w * t
        r1 = s.amp * math.sin(wt)
        r1d = s.amp * self.w * math.cos(wt)
        r1dd = -s.amp * self.w * self.w * math.sin(wt)
        z1 = x[0] - r1                                   # (9)
        z2 = x[1]                                        # (10), yaw reference 0
        z3 = x[2] + c1 * z1 - r1d                        # (11), alpha1 = -c1 z1 (13)
        z4 = x[3] + c2 * z2                              # (12), alpha2 = -c2 z2 (14)
        p1, p2 = phi(x, s.printed_phi2)                  # (4)
        ub1 = -z1 - sum(a * b for a, b in zip(p1, th1)) - c3 * z3 - c1 * (x[2] - r1d) + r1dd  # (21)
        ub2 = -z2 - sum(a * b for a, b in zip(p2, th2)) - c4 * z4 - c2 * x[3]                # (22)
        det = b1[0] * b2[1] - b1[1] * b2[0]              # B_hat = [b1; b2], (20), (23)
        u1 = (b2[1] * ub1 - b1[1] * ub2) / det           # (19)
        u2 = (-b2[0] * ub1 + b1[0] * ub2) / det
        tau = [f * z3 for f in p1] + [f * z4 for f in p2] + [u1 * z3, u2 * z3, u1 * z4, u2 * z4]
        return (z1, z2, z3, z4), (u1, u2), tau

    def rhs(self, t, state):
        z, u, tau = self.control(t, state)
        dx = plant_rhs(state[:4], u, self.coeffs, self.s.printed_phi2)    # (3), q(u) = u
        dhat = []
        for v, g, tt, (lo, hi) in zip(state[4:13], self.gamma, tau, self.box):
            rate = g * tt                                                 # (24)-(27)
            if (v <= lo and rate < 0) or (v >= hi and rate > 0):          # Proj: blocked
                self.box_hits += 1
                rate = 0.0
            dhat.append(rate)
        return list(dx) + dhat + [z[0] ** 2 + z[1] ** 2, u[0] ** 2 + u[1] ** 2]   # (46), (47)


def simulate(s: Scenario | None = None, t_end: float = 20.0, rtol: float = 1e-12,
             atol: float = 1e-14, t_eval=None) -> dict:
    """Integrate the closed loop over [0, t_end]; returns the final state by name, the dense
    solution at t_eval (if given), the solver statistics and whether the box was active."""
    loop = ContinuousLoop(s or Scenario())
    sol = solve_ivp(loop.rhs, (0.0, t_end), loop.initial_state(), method="DOP853", rtol=rtol,
                    atol=atol, t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(sol.message)
    final = dict(zip(STATE_NAMES, map(float, sol.y[:, -1])))
    out = dict(final=final, nfev=sol.nfev, box_active=loop.box_hits > 0)
    if t_eval is not None:
        out["t"], out["y"] = sol.t, sol.y
    return out


if __name__ == "__main__":
    import sys
    import time
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    t0 = time.time()
    r = simulate(t_end=t_end)
    f = r["final"]
    print(f"t_end = {t_end}: z_track = {f['z_track']:.10g}, u_total = {f['u_total']:.10g}, "
          f"pitch = {f['pitch']:.10g}, yaw = {f['yaw']:.3g}, box active: {r['box_active']}, "
          f"{r['nfev']} evaluations, {time.time() - t0:.1f} s")
