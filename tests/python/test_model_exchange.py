"""Model Exchange: both FMUs through fmpy's ME interfaces.

* the plant alone in fmpy.simulate_fmu (CVode) against the CS plant and scipy's DOP853;
* the closed loop in experiment/me_master.py (scipy RK45 / DOP853, time and state events):
  - continuous mode (sample_period = 0), l = 0, against the independent continuous-time
    reference tests/python/reference_continuous.py;
  - sampled mode (sample_period = 1 ms) against the CS closed loop at h = 1 ms;
  - the paper's 50 s scenario with l = 1 in both modes (events, wall time printed: pytest -s);
  - the event storm guard (hysteresis 0, a low max_event_rate) ends in a clean fmi2Discard;
* a fixed parameter set after initialization on an ME instance is refused with a message.
"""
from __future__ import annotations

import os

import numpy as np
import pytest
import fmpy
from fmpy.fmi1 import FMICallException

import reference_continuous
import reference_loop
import run_report
from experiment import cosim, coupling, me_master
from test_plant import exact, signal

TOL = 1e-6
ESTIMATES = ("theta1_hat_1", "theta1_hat_2", "theta1_hat_3", "theta2_hat_1", "theta2_hat_2",
             "beta1_hat_1", "beta1_hat_2", "beta2_hat_1", "beta2_hat_2")
OUTPUTS = cosim.DEFAULT_OUTPUTS + ESTIMATES
PAPER_STOP = 50.0


def report(label: str, stats: me_master.MEStats, extra: str = ""):
    say(f"{label}: {stats.summary()}" + (f"; {extra}" if extra else ""))


def say(line: str):
    print(f"\n[ME] {line}")
    run_report.LINES.append(f"[ME] {line}")


# --- the plant alone ---------------------------------------------------------------------
PLANT_STOP = 20.0
SCHEDULE = [(0.0, (2.0, 1.0)), (5.0, (1.0, 1.0)), (8.0, (1.0, -0.5))]


def input_table(schedule, stop):
    """fmpy's input for piecewise-constant voltages. fmpy interpolates an input table linearly
    and treats a time point given twice as a step: an input event at which it records the
    values before and after (fmpy.simulation.Input.findEvents / interpolate). So every segment
    is given by its two ends, and the steps are exact events. (In fmpy's ME loop the inputs
    are set at output points and events only: CVodeSolver.f does not apply them, and its g,
    which does, is never called for an FMU without event indicators. A ramp would therefore
    be held over each output interval; piecewise-constant inputs are reproduced exactly.)"""
    rows = []
    for k, (start, u) in enumerate(schedule):
        end = schedule[k + 1][0] if k + 1 < len(schedule) else stop
        rows += [(start, *u), (end, *u)]
    return np.array(rows, dtype=[("time", float), ("u1", float), ("u2", float)])


def test_plant_model_exchange_matches_cs_and_dop853(plant_fmu):
    table = input_table(SCHEDULE, PLANT_STOP)
    # set_stop_time=False: fmpy's CVode steps past the stop time (see test_fmpy_cvode_...)
    me = fmpy.simulate_fmu(plant_fmu, fmi_type="ModelExchange", relative_tolerance=1e-10,
                           stop_time=PLANT_STOP, output_interval=1e-3, input=table,
                           output=list(cosim.STATES) + list(cosim.VOLTAGES), set_stop_time=False)
    t = me["time"]
    # the inputs fmpy applied are the clean steps: the rows at 5 s and 8 s come twice
    # (before and after the input event), and every other row has the scheduled value
    for ts in (5.0, 8.0):
        assert np.count_nonzero(np.isclose(t, ts, rtol=0, atol=1e-12)) == 2
    u = signal(SCHEDULE)
    last_before = np.r_[np.diff(t) == 0, False]        # the first of each duplicated pair
    expected = np.array([u(ti) if not lb else u(ti - 1e-6) for ti, lb in zip(t, last_before)])
    assert np.array_equal(np.column_stack([me["u1"], me["u2"]]), expected)

    cs = cosim.run_open_loop(plant_fmu, cosim.VOLTAGES, signal(SCHEDULE), PLANT_STOP, 1e-3,
                             cosim.STATES)
    k = np.rint(t / 1e-3).astype(int)
    assert np.abs(cs["time"][k] - t).max() < 1e-9
    x_me = np.column_stack([me[s] for s in cosim.STATES])
    x_cs = np.column_stack([cs[s] for s in cosim.STATES])[k]
    ref = exact(reference_loop.physical_defaults(), SCHEDULE, (0, 0, 0, 0), cs["time"])[k]
    err_cs, err_ref = np.abs(x_me - x_cs).max(axis=0), np.abs(x_me - ref).max(axis=0)
    say(f"plant, fmpy CVode rtol 1e-10, {t.size} points: max |ME - CS| per state "
          f"{err_cs}, max |ME - DOP853| {err_ref}, max |CS - DOP853| "
          f"{np.abs(x_cs - ref).max():.2e}")
    assert (err_cs < TOL).all() and (err_ref < TOL).all()
    assert np.degrees(np.abs(me["pitch"]).max()) > 2 and np.abs(me["yaw"]).max() > 0.1


# --- closed loop, continuous mode, no quantization ---------------------------------------
CONT_STOP = 50.0


def test_continuous_mode_without_quantization_matches_reference(plant_fmu, ctrl_fmu):
    r, stats = me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=CONT_STOP,
                                            l=(0.0, 0.0), sample_period=0.0, outputs=OUTPUTS,
                                            output_interval=0.01)
    ref = reference_continuous.simulate(t_end=CONT_STOP)
    f, g = stats.final, ref["final"]
    names = cosim.STATES + ESTIMATES
    err = {n: abs(f[n] - g[n]) for n in names}
    rel = {n: abs(f[n] / g[n] - 1) for n in ("z_track", "u_total")}
    report(f"continuous, l = 0, {CONT_STOP:g} s", stats,
           f"max |ME - reference| over states and estimates {max(err.values()):.3e} "
           f"({max(err, key=err.get)}), z_track {f['z_track']:.9g} vs {g['z_track']:.9g} "
           f"(rel {rel['z_track']:.2e}), u_total rel {rel['u_total']:.2e}, "
           f"reference box active: {ref['box_active']}")
    assert not stats.terminated and stats.final_time == pytest.approx(CONT_STOP)
    assert stats.time_events == 0 and stats.state_events == 0     # l = 0: nothing to switch
    # q(u) = u moves with the states: the master's count of input changes between events sees
    # it at (nearly) every step, so its 0 in the quantized runs below is a measurement
    assert stats.u_changes_between_events >= 0.9 * stats.steps, stats
    # l = 0: q(u) = u, eq. (8): the applied voltages are the control law
    assert np.abs(r["u1"] - r["u1_unquantized"]).max() < 1e-9, \
        "u1 (q(u1)) does not follow u1_unquantized with l1 = 0 in continuous mode"
    assert max(err.values()) < TOL, err
    assert rel["z_track"] < 1e-3 and rel["u_total"] < 1e-3, rel


# --- closed loop, sampled mode against Co-Simulation -------------------------------------
def compare_with_cs(me, cs, label):
    assert np.abs(me["time"] - cs["time"]).max() < 1e-9
    err = {n: np.abs(me[n] - cs[n]).max() for n in cosim.STATES + ESTIMATES}
    rel = {n: abs(me[n][-1] / cs[n][-1] - 1) for n in ("z_track", "u_total")}
    say(f"sampled vs CS, {label}: max |ME - CS| over states and estimates "
          f"{max(err.values()):.3e} ({max(err, key=err.get)}), final z_track rel "
          f"{rel['z_track']:.2e}, u_total rel {rel['u_total']:.2e}, "
          f"max |u1 ME - CS| {np.abs(me['u1'] - cs['u1']).max():.3e}")
    assert max(err.values()) < TOL, err
    assert rel["z_track"] < TOL and rel["u_total"] < TOL, rel


@pytest.fixture(scope="module")
def sampled_paper(plant_fmu, ctrl_fmu):
    """The paper's scenario with l = 1 in the sampled mode, 50 s, every 1 ms recorded."""
    return me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=PAPER_STOP,
                                        l=(1.0, 1.0), sample_period=1e-3, outputs=OUTPUTS,
                                        output_interval=1e-3)


@pytest.fixture(scope="module")
def continuous_paper(plant_fmu, ctrl_fmu):
    """The paper's scenario with l = 1 in the continuous mode (default hysteresis), 50 s."""
    return me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=PAPER_STOP,
                                        l=(1.0, 1.0), sample_period=0.0, outputs=OUTPUTS,
                                        output_interval=1e-3)


@pytest.mark.parametrize("period, l", [(1e-3, 0.0), (1e-2, 1.0)],
                         ids=["1ms-l0", "10ms-l1"])
def test_sampled_mode_matches_cs(plant_fmu, ctrl_fmu, period, l):
    """sample_period = h in ME is the CS loop at communication step h."""
    stop = 10.0
    me, stats = me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=stop, l=(l, l),
                                             sample_period=period, outputs=OUTPUTS,
                                             output_interval=period)
    cs = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=stop, step=period, l=(l, l),
                               outputs=OUTPUTS)
    report(f"sampled, T = {period:g} s, l = {l:g}, {stop:g} s", stats)
    assert stats.time_events == round(stop / period) and stats.state_events == 0
    compare_with_cs(me, cs, f"T = h = {period:g} s, l = {l:g}, {stop:g} s")


def test_sampled_mode_matches_cs_paper_scenario(sampled_paper, plant_fmu, ctrl_fmu):
    me, _ = sampled_paper
    cs = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=PAPER_STOP, step=1e-3,
                               l=(1.0, 1.0), outputs=OUTPUTS)
    compare_with_cs(me, cs, f"l = 1, {PAPER_STOP:g} s")
    assert np.array_equal(me["u1"], cs["u1"]) and np.array_equal(me["u2"], cs["u2"])


# --- the paper's scenario in both modes --------------------------------------------------
def quantization_checks(r, l=1.0, hysteresis=0.0):
    """q(u) on the levels of eq. (8) and within its cell widened by the hysteresis."""
    for k in (1, 2):
        q, u = r[f"u{k}"], r[f"u{k}_unquantized"]
        assert np.array_equal(q, np.round(q / l) * l), f"u{k} off the levels of eq. (8)"
        err = np.abs(q - u).max()
        assert err <= l / 2 + hysteresis / 2 + 1e-9, \
            f"|q(u{k}) - u{k}| = {err} > l/2 + hysteresis/2: a switch was missed"


@pytest.mark.parametrize("sample_period", [1e-3, 0.0], ids=["sampled", "continuous"])
def test_voltages_change_only_at_events(plant_fmu, ctrl_fmu, sample_period):
    """With l = 1 the plant's voltages are piecewise constant and change at events only: the
    master compares u1, u2 inside every accepted step with their values after the last event.
    0.1 s holds 100 samples or 18 switches; the 50 s runs below count too, but with a q(u)
    that moves inside the steps they slow to a crawl (the solver chases every jump) instead
    of failing, so this short run is the one that shows such a fault."""
    _, stats = me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=0.1, l=(1.0, 1.0),
                                            sample_period=sample_period, output_interval=None)
    assert stats.u_changes_between_events == 0, stats.u_changes_between_events
    assert stats.time_events + stats.state_events >= 10, stats.summary()


def test_paper_scenario_sampled_mode(sampled_paper):
    r, stats = sampled_paper
    report(f"sampled, l = 1, {PAPER_STOP:g} s", stats,
           f"z_track {stats.final['z_track']:.6g}, u_total {stats.final['u_total']:.6g}")
    assert not stats.terminated and stats.final_time == PAPER_STOP
    assert stats.time_events == 50_000 and stats.state_events == 0
    # sampled data: the plant's voltages are held from one sample to the next
    assert stats.u_changes_between_events == 0, stats.u_changes_between_events
    quantization_checks(r)
    assert r["time"].size == 50_001


def test_paper_scenario_continuous_mode(continuous_paper, ctrl_fmu):
    r, stats = continuous_paper
    hysteresis = cosim.open_fmu(ctrl_fmu).start("quantizer_hysteresis")
    switches = int(sum(np.count_nonzero(np.diff(r[f"u{k}"])) for k in (1, 2)))
    report(f"continuous, l = 1, hysteresis {hysteresis:g} V, {PAPER_STOP:g} s", stats,
           f"z_track {stats.final['z_track']:.6g}, u_total {stats.final['u_total']:.6g}, "
           f"level changes seen on the 1 ms grid {switches}")
    assert not stats.terminated and stats.final_time == pytest.approx(PAPER_STOP)
    assert stats.time_events == 0
    # q(u) keeps its level between the state events that switch it
    assert stats.u_changes_between_events == 0, stats.u_changes_between_events
    # every state event switched a level here, so the grid sees at most as many changes, and
    # the storm guard (max_event_rate = 1e5 per second) was far away
    assert 1000 < stats.state_events < 1e5 * PAPER_STOP
    assert switches <= stats.state_events
    quantization_checks(r, hysteresis=hysteresis)
    # tracking as in Theorem 2: the pitch error stays within a few degrees after 10 s
    late = r["time"] >= 10
    assert np.degrees(np.abs(r["pitch"] - r["pitch_ref"])[late]).max() < 2.0


def test_event_storm_guard_ends_with_discard(plant_fmu, ctrl_fmu):
    r, stats = me_master.run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time=PAPER_STOP,
                                            l=(1.0, 1.0), sample_period=0.0, hysteresis=0.0,
                                            max_event_rate=100.0)
    report("storm guard: continuous, l = 1, hysteresis 0, max_event_rate 100", stats)
    assert stats.terminated
    assert stats.termination.startswith("controller: fmi2NewDiscreteStates")
    assert "returned Discard with terminateSimulation = True" in stats.termination
    assert "quantizer switches" in stats.termination        # the FMU's own message
    assert 100 <= stats.state_events <= 2 * 100 + 1         # one window, maybe two
    assert stats.final_time < PAPER_STOP
    assert r["time"][-1] <= stats.final_time + 1e-12


# --- parameters after initialization -----------------------------------------------------
@pytest.mark.parametrize("mode", ["EventMode", "ContinuousTimeMode"])
def test_fixed_parameter_after_initialization_is_refused(ctrl_fmu, mode):
    m = coupling.Instance(ctrl_fmu, coupling.MODEL_EXCHANGE, "controller")
    try:
        m.initialize()
        m.model.newDiscreteStates()
        if mode == "ContinuousTimeMode":
            m.model.enterContinuousTimeMode()
        vr = m.fmu.variable("c1").valueReference
        with pytest.raises(FMICallException) as e:
            m.model.setReal([vr], [7.0])
        assert e.value.status == 3                          # fmi2Error
        errors = [text for status, _, text in m.messages if status == "Error"]
        assert errors and "c1" in errors[-1] and "fmi2SetReal" in errors[-1], m.messages
        assert mode in errors[-1]
        assert m.model.getReal([vr]) == [6.0]               # unchanged
    finally:
        m.close()


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_cvode_past_a_defined_stop_time_is_refused(fmu_dir, version):
    """fmpy's CVode (0.3.32) calls CVode in CV_NORMAL mode without CVodeSetStopTime, so its
    last step evaluates the derivatives past the stop time before it interpolates back. With
    the stop time passed to the FMU (fmpy's default set_stop_time=True), the standard says the
    FMU "has to return fmiError" when the environment computes past stopTime: fmiSetTime says
    so, and the run fails loudly. The README gives fmpy users set_stop_time=False."""
    path = os.path.join(fmu_dir, cosim.PLANT_FILE) if version == 2 else \
        os.path.join(fmu_dir, "fmi3", cosim.PLANT_FILE)
    messages = []

    def logger(*args):
        messages.append(" ".join(str(a) for a in args))
    kwargs = dict(fmi_type="ModelExchange", stop_time=5.0, output=["pitch"],
                  start_values={"u1": 2.0, "u2": 1.0}, output_interval=1e-2,
                  relative_tolerance=1e-8)
    with pytest.raises(Exception):
        fmpy.simulate_fmu(path, logger=logger, **kwargs)
    assert any(f"fmi{version}SetTime" in m and "is past the stop time 5" in m for m in messages), messages
    fmpy.simulate_fmu(path, set_stop_time=False, **kwargs)
