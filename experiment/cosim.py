"""A small fixed-step Co-Simulation master (FMI 2.0 or 3.0) for the paper's closed loop.

Two FMUs are coupled: the plant `Helicopter2DOF` (eqs. 3-7) and the controller
`QuantizedAdaptiveController` (eqs. 8-27, metrics 45-47). At every communication point
t_k = k*h the master

    1. reads the plant outputs x(t_k) (eq. 1) and sets them as the controller inputs,
    2. (optionally) sets the external reference r(t_k), r'(t_k), r''(t_k),
    3. reads the quantized voltages q(u(t_k)) (eq. 8) from the controller -- they have direct
       feedthrough, so they already belong to the inputs just set -- and sets them on the plant,
    4. calls doStep(t_k, h) on both.

This is exactly the sampled-data loop of tests/python/reference_loop.py: q(u(t_k)) is held over
[t_k, t_k+h], and the controller integrates its estimates and metrics with the same held values.

The FMU wrapper and the exchange are experiment/coupling.py's (this is its MAIN_ORDER); here
are the main job's entry points: run_closed_loop, the sweep over l in worker processes, and
run_open_loop for one FMU alone.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import queue as _queue
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from experiment import coupling
# also what run.py and the tests take from here
from experiment.coupling import (CONTROLLER_FILE, EXTERNAL_REFERENCE, PLANT_FILE, STATES,  # noqa: F401
                                 VOLTAGES, open_fmu)

DEFAULT_OUTPUTS = STATES + ("pitch_ref", "yaw_ref", "u1", "u2", "u1_unquantized",
                            "u2_unquantized", "z_norm", "mu", "z_track", "u_total")


def run_closed_loop(plant_fmu, ctrl_fmu, stop_time: float = 50.0, step: float = 1e-3,
                    l: Sequence[float] = (0.0, 0.0), params: Mapping | None = None,
                    plant_params: Mapping | None = None,
                    outputs: Iterable[str] = DEFAULT_OUTPUTS, record_every: int = 1,
                    progress: Callable[[float], None] | None = None,
                    reference: Callable[[float], Sequence[float]] | None = None) -> np.ndarray:
    """Co-simulate plant and controller from t = 0 to stop_time with communication step `step`.

    l            quantization intervals (l1, l2) of eq. (8); (0, 0) = no quantization
    params       controller start values (name -> value), applied after l
    plant_params plant start values (physical parameters, phi2_printed, x(0) via the outputs)
    outputs      names to record; plant outputs come from the plant, everything else from the
                 controller (then the plant, e.g. its calculated parameters)
    record_every record every n-th communication point (and always the last)
    progress     called with the completed fraction, about every 1 %
    reference    t -> the six EXTERNAL_REFERENCE values; turns on external_reference
    Returns a structured array with 'time' and one field per output.
    """
    ctrl_start = {"l1": float(l[0]), "l2": float(l[1]), **(params or {})}
    if reference is not None:
        ctrl_start["external_reference"] = True
    return coupling.run_cosim(plant_fmu, ctrl_fmu, coupling.MAIN_ORDER, stop_time, step,
                              ctrl_start, plant_params, outputs, record_every, progress,
                              reference)


def run_open_loop(fmu, inputs: Sequence[str], signal: Callable[[float], Sequence[float]],
                  stop_time: float, step: float, outputs: Sequence[str],
                  start_values: Mapping | None = None) -> np.ndarray:
    """Drive one FMU alone: at each t_k set `inputs` to signal(t_k), record `outputs`, doStep."""
    n, time_at, _ = coupling.clock(coupling.MAIN_ORDER, stop_time, step)
    data = np.empty((n + 1, 1 + len(outputs)))
    with coupling.slave(fmu, start_values) as s:
        vin, vout = s.vrs(inputs), s.vrs(outputs)
        in_buf, out_buf = coupling.Buffer(len(inputs)), coupling.Buffer(len(outputs))
        for k in range(n + 1):
            t = time_at(k)
            in_buf.np[:] = signal(t)
            s.set(vin, in_buf)
            s.get(vout, out_buf)
            data[k, 0], data[k, 1:] = t, out_buf.np
            if k < n:
                s.step(t, step)
    return coupling.table(["time"] + list(outputs), data)


# --- the sweep over quantization intervals, in worker processes ---------------------------
_progress_queue = None


def _init_worker(queue):
    global _progress_queue
    _progress_queue = queue


def _sweep_job(plant_dir: str, ctrl_dir: str, level: float, kwargs: dict):
    report = (lambda f: _progress_queue.put((level, f))) if _progress_queue is not None else None
    return level, run_closed_loop(plant_dir, ctrl_dir, l=(level, level), progress=report, **kwargs)


def _drain(queue, progress):
    while True:
        try:
            level, fraction = queue.get_nowait()
        except _queue.Empty:
            return
        if progress is not None:
            progress(level, fraction)


def run_sweep(plant_fmu, ctrl_fmu, levels: Sequence[float], workers: int = 2,
              progress: Callable[[float, float], None] | None = None, **kwargs) -> dict:
    """run_closed_loop for each quantization interval l1 = l2 = l (Table I), in `workers`
    processes. The FMUs are extracted once, here; the workers load the extracted copies.
    progress(l, fraction) is called in this process. Returns {l: result}."""
    plant, ctrl = open_fmu(plant_fmu), open_fmu(ctrl_fmu)
    levels = [float(a) for a in levels]
    if workers <= 1 or len(levels) == 1:
        return {a: run_closed_loop(plant, ctrl, l=(a, a), **kwargs,
                                   progress=(lambda f, a=a: progress(a, f)) if progress else None)
                for a in levels}
    ctx = multiprocessing.get_context()
    queue = ctx.Queue()
    results = {}
    with concurrent.futures.ProcessPoolExecutor(min(workers, len(levels)), mp_context=ctx,
                                                initializer=_init_worker,
                                                initargs=(queue,)) as pool:
        pending = {pool.submit(_sweep_job, plant.unzipdir, ctrl.unzipdir, a, kwargs)
                   for a in levels}
        while pending:
            done, pending = concurrent.futures.wait(pending, timeout=0.2)
            _drain(queue, progress)
            for f in done:
                level, result = f.result()          # re-raises a worker's exception here
                results[level] = result
    _drain(queue, progress)                 # the workers have exited: their last reports
    return {a: results[a] for a in levels}
