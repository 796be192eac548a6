"""The plant FMU alone against scipy's DOP853 solution of eqs. (3)-(7).

The equations are written out again here (not taken from reference_loop) so that the FMU is
compared with a third, independent transcription of the paper. The inputs are piecewise
constant, switching at communication points, so the exact solution is the concatenation of
smooth segments and a correct co-simulation FMU must match it at every t_k.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference_loop
from experiment import cosim, coupling

TOL = 1e-6          # rad and rad/s, at every communication point
T_END = 20.0
# Inputs that keep the helicopter in a sensible range: pitch settles between 5 and 28 deg
# (sin x1 ~ beta11 (u1 + u2) / theta1_2, eqs. 3-6), the yaw rate stays below ~0.3 rad/s.
CONSTANT = [(0.0, (2.0, 1.0))]
STEPS = [(0.0, (2.0, 1.0)), (5.0, (10.0, 7.0)), (12.0, (6.0, 6.0))]


def coefficients(p: dict):
    """theta1, theta2 of eq. (5) and the input matrix of eqs. (3), (6), (7)."""
    jp = p["I_p"] + p["m"] * p["l_cm"] ** 2
    th1 = np.array([p["D_Vp"], p["m"] * p["g"] * p["l_cm"], p["m"] * p["l_cm"] ** 2]) / jp
    th2 = np.array([p["D_Vy"], 2 * p["m"] * p["l_cm"] ** 2]) / p["I_y"]
    b = np.array([[p["K_pp"] / jp, p["K_py"] / jp],
                  [-p["K_yp"] / p["I_y"], p["K_yy"] / p["I_y"]]])
    return th1, th2, b


def exact(phys: dict, schedule, x0, times, printed_phi2=False, rtol=1e-12, atol=1e-12):
    """DOP853 of eq. (3) with phi of eq. (4), segment by segment."""
    th1, th2, b = coefficients(phys)

    def rhs(t, x, u):
        x1, x2, x3, x4 = x
        s, c = math.sin(x1), math.cos(x1)
        phi1 = np.array([-x3, -s, x4 * x4 * c * s])
        # eq. (4) prints x2*x4; the Euler-Lagrange derivation gives the Coriolis term x3*x4
        phi2 = np.array([-x4, -(x2 if printed_phi2 else x3) * x4 * c * s])
        return [x3, x4, phi1 @ th1 + b[0] @ u, phi2 @ th2 + b[1] @ u]

    out = np.empty((len(times), 4))
    x = np.asarray(x0, float)
    # segment i runs from the first communication point at or after its switching time
    idx = [int(np.searchsorted(times, start - 1e-9)) for start, _ in schedule] + [len(times) - 1]
    for (_, u), i0, i1 in zip(schedule, idx, idx[1:]):
        sol = solve_ivp(rhs, (times[i0], times[i1]), x, method="DOP853", rtol=rtol,
                        atol=atol, t_eval=times[i0:i1 + 1], args=(np.array(u),))
        assert sol.success, sol.message
        out[i0:i1 + 1] = sol.y.T
        x = sol.y[:, -1]
    return out


def signal(schedule):
    def u(t):
        return next(v for start, v in reversed(schedule) if t >= start - 1e-9)
    return u


def simulate(plant_fmu, schedule, step, start_values=None):
    return cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, signal(schedule), T_END, step,
                               cosim.STATES, start_values)


def states(r):
    return np.column_stack([r[s] for s in cosim.STATES])


@pytest.mark.parametrize("step", [1e-3, 1e-2, 1e-1])
@pytest.mark.parametrize("schedule", [CONSTANT, STEPS], ids=["constant", "steps"])
def test_plant_matches_dop853(plant_fmu, schedule, step):
    r = simulate(plant_fmu, schedule, step)
    ref = exact(reference_loop.physical_defaults(), schedule, (0, 0, 0, 0), r["time"])
    err = np.abs(states(r) - ref).max(axis=0)
    assert (err < TOL).all(), f"max |FMU - DOP853| per state {err} (h = {step})"
    # the scenario really moves the plant (a frozen FMU would fail above, but say why)
    assert np.degrees(np.abs(r["pitch"]).max()) > 5 and np.abs(r["yaw"]).max() > 0.1


def test_calculated_parameters_follow_eqs_5_to_7(plant_fmu):
    phys = dict(reference_loop.physical_defaults(), m=1.2, I_y=0.05)   # not the defaults
    th1, th2, b = coefficients(phys)
    names = ["theta1_1", "theta1_2", "theta1_3", "theta2_1", "theta2_2",
             "beta11", "beta12", "beta21", "beta22"]
    expected = list(th1) + list(th2) + [b[0, 0], b[0, 1], -b[1, 0], b[1, 1]]
    with coupling.slave(plant_fmu, phys) as s:
        got = s.get_values(names)
    for n, e in zip(names, expected):
        assert got[n] == pytest.approx(e, rel=1e-12), n


def test_physical_parameters_are_used(plant_fmu):
    base = reference_loop.physical_defaults()
    phys = dict(base, m=1.2, K_yp=0.8 * base["K_yp"])
    r = simulate(plant_fmu, STEPS, 1e-2, phys)
    ref = exact(phys, STEPS, (0, 0, 0, 0), r["time"])
    default = exact(base, STEPS, (0, 0, 0, 0), r["time"])
    assert np.abs(states(r) - ref).max() < TOL
    assert np.abs(ref - default).max() > 1e3 * TOL      # the change is visible


def test_initial_state_from_start_values(plant_fmu):
    x0 = dict(pitch=0.3, yaw=-0.2, pitch_rate=0.1, yaw_rate=0.05)
    r = simulate(plant_fmu, CONSTANT, 1e-2, x0)
    assert [r[s][0] for s in cosim.STATES] == list(x0.values())
    ref = exact(reference_loop.physical_defaults(), CONSTANT, list(x0.values()), r["time"])
    assert np.abs(states(r) - ref).max() < TOL


def test_phi2_printed(plant_fmu):
    """phi2_printed = true gives the paper's printed -x2 x4 cos x1 sin x1 of eq. (4)."""
    x0 = dict(pitch=0.5, yaw=1.0, pitch_rate=0.0, yaw_rate=0.4)
    sched = [(0.0, (6.0, 6.0))]
    r = simulate(plant_fmu, sched, 1e-2, dict(x0, phi2_printed=True))
    phys, t = reference_loop.physical_defaults(), r["time"]
    printed = exact(phys, sched, list(x0.values()), t, printed_phi2=True)
    derived = exact(phys, sched, list(x0.values()), t, printed_phi2=False)
    assert np.abs(states(r) - printed).max() < TOL
    assert np.abs(printed - derived).max() > 1e3 * TOL   # the two forms are distinguishable


def smooth_inputs(t):
    return (8 + 4 * math.sin(0.5 * t), 6 + 3 * math.cos(0.3 * t))


# The internal RK4 takes one substep at 1 ms (its error then comes from rounding) and enough
# substeps at 10 and 100 ms for its tolerance; a reference at 1e-13 over 1 ms segments agrees with
# an extended-precision RK4 to 1e-14 rad over these 20 s.
@pytest.mark.parametrize("step,bound", [(1e-3, 1e-12), (1e-2, 1e-9), (1e-1, 1e-9)])
def test_plant_accuracy_with_inputs_held_per_step(plant_fmu, step, bound):
    r = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, smooth_inputs, T_END, step, cosim.STATES)
    t = r["time"]
    schedule = [(tk, smooth_inputs(tk)) for tk in t[:-1]]
    ref = exact(reference_loop.physical_defaults(), schedule, (0, 0, 0, 0), t, rtol=1e-13, atol=1e-15)
    err = np.abs(states(r)[:, :2] - ref[:, :2]).max()
    print(f"h = {step}: max |angle - reference| over {T_END} s = {err:.2e} rad")
    assert err <= bound, f"h = {step}: {err:.3e} rad > {bound}"
    assert np.abs(r["yaw"]).max() > 1.0      # the scenario moves both axes
