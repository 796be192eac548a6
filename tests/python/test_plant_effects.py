"""The plant's hardware-like effects against scipy on an ODE written out again here.

The six-state model (eq. 3 with the motor lags, the thrust map and smoothed Coulomb friction,
as documented in crates/aero-models/src/helicopter.html) is transcribed independently of the FMU and of
tests/python/test_plant.py's four-state one, and solved with DOP853 at tight tolerances segment
by segment (inputs held per communication step). Compared with it: the Co-Simulation FMU at
1, 10 and 100 ms (the FMU's substep choice must see the lags' 1/T and the friction's slope),
the yaw axis decaying under Coulomb and viscous friction alone, and the Model Exchange FMU
under fmpy's CVode.
"""
from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference_loop
from experiment import cosim
from test_model_exchange import input_table, say
from test_plant import coefficients, signal, smooth_inputs

MOTORS = ("motor_voltage_1", "motor_voltage_2")
STATES = tuple(cosim.STATES) + MOTORS
# Every effect on, at figures of the order the documentation gives (the lags' 0.02-0.1 s), the
# default smoothing velocity 0.01 rad/s. The yaw's friction is small: the yaw torque of these
# inputs is a difference of the two motors' (0.05 rad/s^2 with the thrust map), which the
# issue's 0.5 rad/s^2 would hold at rest.
EFFECTS = dict(motor_time_constant_1=0.04, motor_time_constant_2=0.08, thrust_nonlinearity=0.5,
               thrust_reference_voltage=18.0, coulomb_pitch=0.3, coulomb_yaw=0.02,
               coulomb_smoothing_velocity=0.01)


def rhs_with_effects(phys: dict, effects: dict):
    """dx/dt of [pitch, yaw, pitch rate, yaw rate, v1, v2] for held inputs u."""
    th1, th2, b = coefficients(phys)
    tau = (effects["motor_time_constant_1"], effects["motor_time_constant_2"])
    eps, vref = effects["thrust_nonlinearity"], effects["thrust_reference_voltage"]
    fc = (effects["coulomb_pitch"], effects["coulomb_yaw"])
    ws = effects["coulomb_smoothing_velocity"]

    def thrust(w):            # (1 - eps) w + eps w |w| / V_ref
        return w * ((1 - eps) + eps * abs(w) / vref)

    def f(t, x, u):
        x1, x2, x3, x4, v1, v2 = x
        s, c = math.sin(x1), math.cos(x1)
        # a motor without a lag (T = 0) drives its thrust with u itself; its state rests
        w = [v if T > 0 else uk for v, uk, T in zip((v1, v2), u, tau)]
        g = np.array([thrust(w[0]), thrust(w[1])])
        dx3 = -th1[0] * x3 - th1[1] * s + th1[2] * x4 * x4 * c * s + b[0] @ g \
            - fc[0] * math.tanh(x3 / ws)
        dx4 = -th2[0] * x4 - th2[1] * x3 * x4 * c * s + b[1] @ g - fc[1] * math.tanh(x4 / ws)
        dv = [(uk - v) / T if T > 0 else 0.0 for v, uk, T in zip((v1, v2), u, tau)]
        return [x3, x4, dx3, dx4, dv[0], dv[1]]
    return f


def reference(f, schedule, x0, times, rtol=1e-13, atol=1e-15):
    """DOP853 of f at the communication points `times`, segment by segment of the
    piecewise-constant `schedule` [(start, u), ...]."""
    out = np.empty((len(times), len(x0)))
    x = np.asarray(x0, float)
    # segment i runs from the first communication point at or after its switching time
    idx = [int(np.searchsorted(times, start - 1e-9)) for start, _ in schedule] + [len(times) - 1]
    for (_, u), i0, i1 in zip(schedule, idx, idx[1:]):
        sol = solve_ivp(f, (times[i0], times[i1]), x, method="DOP853", rtol=rtol, atol=atol,
                        t_eval=times[i0:i1 + 1], args=(np.array(u),))
        assert sol.success, sol.message
        out[i0:i1 + 1] = sol.y.T
        x = sol.y[:, -1]
    return out


def table(r, names):
    return np.column_stack([r[n] for n in names])


T_END = 10.0


# With every effect on, the FMU's RK4 against DOP853 at rtol 1e-13 (inputs changing every
# step). The angles within 1e-11 rad at 1 ms, 1e-10 rad at 10 and 100 ms (measured: 9e-13,
# 3e-12, 5e-12: the friction's slope F/w_s = 30 1/s at rest and the lags' 1/T = 25 1/s are in
# the substep choice); the voltages within 5e-10 of their size (measured 3e-11 to 8e-11: the
# lags' local errors at solver_tolerance 1e-10 relative to |x|, which the voltages dominate).
@pytest.mark.parametrize("step,bound", [(1e-3, 1e-11), (1e-2, 1e-10), (1e-1, 1e-10)])
def test_plant_with_effects_matches_dop853(plant_fmu, step, bound):
    r = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, smooth_inputs, T_END, step, STATES,
                            EFFECTS)
    t = r["time"]
    schedule = [(tk, smooth_inputs(tk)) for tk in t[:-1]]
    f = rhs_with_effects(reference_loop.physical_defaults(), EFFECTS)
    ref = reference(f, schedule, [0.0] * 6, t)
    got = table(r, STATES)
    err_angles = np.abs(got[:, :2] - ref[:, :2]).max()
    err_v = np.abs(got[:, 4:] - ref[:, 4:]).max() / 12.0      # relative to the voltages' size
    say(f"plant with effects, h = {step}: max |angle - DOP853| over {T_END} s = "
        f"{err_angles:.2e} rad, motor voltages {err_v:.2e} relative")
    assert err_angles <= bound and err_v <= 5e-10, (err_angles, err_v)
    # The effects matter: the ideal plant under the same inputs is far away.
    ideal = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, smooth_inputs, T_END, step,
                                cosim.STATES)
    assert np.abs(table(ideal, cosim.STATES)[:, :2] - got[:, :2]).max() > 1e-2
    assert np.abs(r["yaw"]).max() > 0.5 and np.abs(r["pitch"]).max() > 0.1


def test_yaw_friction_decay(plant_fmu):
    """The yaw axis spinning down with no input, level pitch: dw/dt = -F tanh(w/w_s) - th21 w,
    at each 10 ms point against solve_ivp of that scalar ODE, and the FMU's own der(yaw_rate)
    against the formula (the deceleration)."""
    phys = reference_loop.physical_defaults()
    fc, ws = 0.5, 0.02
    th21 = phys["D_Vy"] / phys["I_y"]
    start = dict(coulomb_yaw=fc, coulomb_smoothing_velocity=ws, yaw_rate=1.5)
    r = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, lambda t: (0.0, 0.0), 6.0, 1e-2,
                            cosim.STATES + ("der(yaw_rate)",), start)
    t = r["time"]
    sol = solve_ivp(lambda _, w: [-fc * math.tanh(w[0] / ws) - th21 * w[0]], (0.0, t[-1]),
                    [1.5], method="DOP853", rtol=1e-13, atol=1e-15, t_eval=t)
    err = np.abs(r["yaw_rate"] - sol.y[0]).max()
    decel = -fc * np.tanh(r["yaw_rate"] / ws) - th21 * r["yaw_rate"]
    err_decel = np.abs(r["der(yaw_rate)"] - decel).max()
    say(f"yaw friction decay, 10 ms: max |yaw rate - DOP853| {err:.2e} rad/s, "
        f"max |der(yaw_rate) - formula| {err_decel:.2e}")
    assert err < 1e-9 and err_decel < 1e-12
    # Friction stops the spin in finite time (about 1.9 s); viscous damping alone would leave
    # 1.5 e^(-0.4374 t) = 0.11 rad/s at 6 s.
    assert abs(r["yaw_rate"][-1]) < 1e-6 and r["yaw_rate"][100] > 0.5
    assert np.all(r["pitch"] == 0.0) and np.all(r["pitch_rate"] == 0.0)


def test_model_exchange_with_effects_matches_cs_and_dop853(plant_fmu):
    """fmpy's CVode on the ME FMU with every effect on (six states), piecewise-constant inputs
    (exact input events), against the CS FMU at 1 ms and DOP853 of the transcription."""
    schedule = [(0.0, (8.0, 4.0)), (3.0, (2.0, -3.0)), (6.0, (10.0, 6.0))]
    stop = 10.0
    # set_stop_time=False: fmpy's CVode steps past the stop time (test_model_exchange)
    me = fmpy.simulate_fmu(plant_fmu, fmi_type="ModelExchange", relative_tolerance=1e-10,
                           stop_time=stop, output_interval=1e-3, start_values=EFFECTS,
                           input=input_table(schedule, stop), output=list(STATES),
                           set_stop_time=False)
    cs = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, signal(schedule), stop, 1e-3, STATES,
                             EFFECTS)
    t = me["time"]
    k = np.rint(t / 1e-3).astype(int)
    assert np.abs(cs["time"][k] - t).max() < 1e-9
    f = rhs_with_effects(reference_loop.physical_defaults(), EFFECTS)
    ref = reference(f, schedule, [0.0] * 6, cs["time"], rtol=1e-12, atol=1e-14)[k]
    x_me, x_cs = table(me, STATES), table(cs, STATES)[k]
    scale = np.array([1, 1, 1, 1, 10, 10])           # the voltages relative to ~10 V
    err_cs = (np.abs(x_me - x_cs) / scale).max(axis=0)
    err_ref = (np.abs(x_me - ref) / scale).max(axis=0)
    say(f"plant with effects, fmpy CVode rtol 1e-10: max |ME - CS| per state {err_cs}, "
        f"max |ME - DOP853| {err_ref}, max |CS - DOP853| {(np.abs(x_cs - ref) / scale).max():.2e}")
    assert (err_cs < 1e-6).all() and (err_ref < 1e-6).all()
    # the lags moved and the states reached the importer
    assert me["motor_voltage_1"].max() > 9.0 and me["motor_voltage_2"].min() < -2.5
