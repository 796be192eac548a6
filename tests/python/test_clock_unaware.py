"""The FMI 3.0 sampled controller and AeroDAQ in an importer that knows nothing of clocks
(tests/python/clock_unaware.py: fmpy's own Model Exchange algorithm with its fixed-step Euler
and its CVode, and a Co-Simulation master with event mode, none of which calls fmi3SetClock),
over the paper's 50 s loop with l = 1 sampled every 1 ms, against the FMI 2.0 FMUs in the same
master (Model Exchange: the FMI 2.0 sampled mode, its time events) or in plain FMI 2.0
Co-Simulation (which samples at every communication point). The same arithmetic runs in both
versions, so every recorded double must be the same bits; the 3-FMU loop has the DAQ's effects
on (encoder, rate filter, delay, noise)."""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from clock_unaware import (CS, CS_EVENT_MODE, ME, Connection, Loop, Part, simulate_cs_event_mode,
                           simulate_cs_plain, simulate_me)
from experiment import cosim

STOP = 50.0
PERIOD = 1e-3
CONTROLLER = {"l1": 1.0, "l2": 1.0, "sample_period": PERIOD}
DAQ_FILE = "AeroDAQ.fmu"
DAQ = {"sample_period": PERIOD, "encoder_counts": 4096.0, "yaw_encoder_counts": 8192.0,
       "rate_filter_cutoff": 50.0, "delay_samples": 2.0, "noise_angle_std": 1e-4,
       "noise_rate_std": 1e-3, "noise_seed": 7.0}
MEAS = tuple(f"{s}_meas" for s in cosim.STATES)


def _path(fmu_dir: str, version: int, name: str) -> str:
    return os.path.join(fmu_dir, name) if version == 2 else os.path.join(fmu_dir, "fmi3", name)


def _loop(fmu_dir: str, version: int, interface: str, daq: bool, period: float = PERIOD):
    """The parts in the loop's order, its connections and what is recorded."""
    plant = Part(_path(fmu_dir, version, cosim.PLANT_FILE), {}, "plant", interface)
    ctrl = Part(_path(fmu_dir, version, cosim.CONTROLLER_FILE),
                {**CONTROLLER, "sample_period": period}, "controller", interface)
    record = [(plant, cosim.STATES), (ctrl, cosim.VOLTAGES + ("z_track", "u_total"))]
    if not daq:
        return ([plant, ctrl], [Connection.of(plant, cosim.STATES, ctrl, cosim.STATES),
                                Connection.of(ctrl, cosim.VOLTAGES, plant, cosim.VOLTAGES)], record)
    d = Part(_path(fmu_dir, version, DAQ_FILE), {**DAQ, "sample_period": period}, "daq", interface)
    return ([plant, d, ctrl],
            [Connection.of(plant, cosim.STATES, d, cosim.STATES),
             Connection.of(d, MEAS, ctrl, cosim.STATES),
             Connection.of(ctrl, cosim.VOLTAGES, d, ("u1_cmd", "u2_cmd")),
             Connection.of(d, cosim.VOLTAGES, plant, cosim.VOLTAGES)],
            record + [(d, MEAS)])


def _same_bits(a: np.ndarray, b: np.ndarray, what: str):
    assert a.shape == b.shape, f"{what}: {a.shape} vs {b.shape}"
    differ = np.nonzero(a.view(np.uint64) != b.view(np.uint64))
    if differ[0].size:
        i, j = differ[0][0], differ[1][0]
        raise AssertionError(f"{what}: first difference at t = {a[i, 0]!r}, column {j}: "
                             f"{a[i, j]!r} vs {b[i, j]!r}")


def _not_trivial(rows: np.ndarray):
    u1 = rows[:, 5]
    assert np.unique(u1).size > 10, "q(u1) hardly changed: the controller did not sample"
    assert rows[-1, 8] > 0.0, "u_total"


def _run_me(args):
    """One Model Exchange run, in a worker process: the FMI 2.0 and 3.0 runs of a comparison
    run side by side (the 50 s loop under CVode costs about 150 s per run, 230 s with the DAQ)."""
    fmu_dir, version, solver, daq = args
    parts, connections, record = _loop(fmu_dir, version, ME, daq)
    # CVode steps past the stop time (test_model_exchange): as fmpy's users must, it is not
    # passed to the FMUs there
    return simulate_me(Loop(parts, connections), solver, STOP, PERIOD, record,
                       relative_tolerance=1e-6, set_stop_time=solver == "Euler")


@pytest.mark.parametrize("daq", [False, True], ids=["2-FMU", "3-FMU"])
@pytest.mark.parametrize("solver", ["Euler", "CVode"])
def test_model_exchange_without_clocks_equals_the_fmi2_sampled_mode(fmu_dir, solver, daq):
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as pool:
        (r2, e2), (r3, e3) = pool.map(_run_me, [(fmu_dir, v, solver, daq) for v in (2, 3)])
    print(f"\n[clock-unaware ME, {solver}, {'3' if daq else '2'} FMUs] {len(r3)} rows, "
          f"{e3} time events")
    assert e3 == e2 == round(STOP / PERIOD)
    _same_bits(r2, r3, f"ME {solver}")
    _not_trivial(r3)


@pytest.mark.parametrize("daq", [False, True], ids=["2-FMU", "3-FMU"])
def test_co_simulation_with_event_mode_without_clocks_equals_fmi2(fmu_dir, daq):
    """The 3-FMU loop runs at T = 1/1024 s: the DAQ's rate filter divides by the time between
    samples, which plain FMI 2.0 Co-Simulation takes from the master's communication points
    (k·T) and Event Mode from the instance's time ((k − 1)·T + T); at 1 ms the two differ in
    the last bit, at 1/1024 s both are exact, so the same arithmetic runs."""
    period = 1.0 / 1024.0 if daq else PERIOD
    parts, connections, record = _loop(fmu_dir, 2, CS, daq, period)
    r2 = simulate_cs_plain(parts, connections, STOP, period, record)
    parts, connections, record = _loop(fmu_dir, 3, CS_EVENT_MODE, daq, period)
    r3, events = simulate_cs_event_mode(parts, connections, STOP, period, record)
    assert events == round(STOP / period)
    _same_bits(r2, r3, "CS with event mode")
    _not_trivial(r3)
