"""A small fixed-step FMI 2.0 Co-Simulation master for the paper's closed loop.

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

Speed: the main job runs 250 000 communication steps of two FMUs, so the loop calls the raw
ctypes functions of the FMU libraries with preallocated value-reference / value arrays instead of
fmpy's list-converting getReal/setReal, and checks each status itself. Value references are
always looked up by name in modelDescription.xml.
"""
from __future__ import annotations

import atexit
import concurrent.futures
import math
import multiprocessing
import os
import queue as _queue
import shutil
import tempfile
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import fmpy
from fmpy.fmi2 import FMU2Slave, fmi2OK, fmi2Real, fmi2True, fmi2ValueReference

PLANT_FILE = "Helicopter2DOF.fmu"
CONTROLLER_FILE = "QuantizedAdaptiveController.fmu"

STATES = ("pitch", "yaw", "pitch_rate", "yaw_rate")          # x of eq. (1)
VOLTAGES = ("u1", "u2")                                       # q(u) of eq. (8), applied to (36)
EXTERNAL_REFERENCE = ("pitch_ref_ext", "pitch_ref_ext_d1", "pitch_ref_ext_d2",
                      "yaw_ref_ext", "yaw_ref_ext_d1", "yaw_ref_ext_d2")
DEFAULT_OUTPUTS = STATES + ("pitch_ref", "yaw_ref", "u1", "u2", "u1_unquantized",
                            "u2_unquantized", "z_norm", "mu", "z_track", "u_total")

_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


class FMUError(RuntimeError):
    """An FMI call returned something other than fmi2OK."""


class ExtractedFMU:
    """An FMU unzipped once, with its model description; reused by every run in a process."""

    def __init__(self, path: str, unzipdir: str, model_description):
        self.path, self.unzipdir, self.model_description = path, unzipdir, model_description
        self._by_name = {v.name: v for v in model_description.modelVariables}

    def variable(self, name: str):
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"{self.model_description.modelName} has no variable {name!r}") from None

    def names(self, causality: str | None = None) -> list[str]:
        return [v.name for v in self.model_description.modelVariables
                if causality is None or v.causality == causality]

    def start(self, name: str):
        """The start value of `name` from modelDescription.xml, converted to its Python type."""
        v = self.variable(name)
        if v.start is None:
            return None
        if v.type == "Boolean":
            return v.start in (True, "true", "1", 1)
        if v.type in ("Integer", "Enumeration"):
            return int(v.start)
        return float(v.start) if v.type == "Real" else v.start


_EXTRACTED: dict[tuple, ExtractedFMU] = {}
_TEMP_DIRS: list[str] = []


@atexit.register
def _remove_temp_dirs():
    for d in _TEMP_DIRS:
        shutil.rmtree(d, ignore_errors=True)


def open_fmu(fmu: "str | os.PathLike | ExtractedFMU") -> ExtractedFMU:
    """Extract an .fmu once per process (fmpy.extract) and cache it; a directory is taken as an
    already extracted FMU (that is how worker processes reuse the parent's extraction)."""
    if isinstance(fmu, ExtractedFMU):
        return fmu
    path = os.path.realpath(fmu)
    if not os.path.exists(path):
        raise FileNotFoundError(f"FMU not found: {path}")
    st = os.stat(path)
    key = (path, st.st_mtime_ns, st.st_size)     # a rebuilt FMU is extracted afresh
    if key not in _EXTRACTED:
        if os.path.isdir(path):
            unzipdir = path
        else:
            unzipdir = tempfile.mkdtemp(prefix="cosim_" + os.path.basename(path)[:-4] + "_")
            _TEMP_DIRS.append(unzipdir)
            fmpy.extract(path, unzipdir=unzipdir)
        md = fmpy.read_model_description(unzipdir)
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise FMUError(f"{path}: expected an FMI 2.0 Co-Simulation FMU")
        _EXTRACTED[key] = ExtractedFMU(path, unzipdir, md)
    return _EXTRACTED[key]


def set_by_type(instance, variable, value):
    """Set one variable through fmpy's typed setter (FMU2Slave or FMU2Model; not the hot path)."""
    vr = [variable.valueReference]
    if variable.type == "Real":
        instance.setReal(vr, [float(value)])
    elif variable.type == "Boolean":
        instance.setBoolean(vr, [bool(value)])
    elif variable.type in ("Integer", "Enumeration"):
        instance.setInteger(vr, [int(value)])
    else:
        instance.setString(vr, [str(value)])


def recording_plan(plant, ctrl, outputs):
    """Which recorded names are read from the plant (its outputs, or names only it has) and
    which from the controller; a misspelt name fails here, before the run."""
    outputs = list(outputs)
    plant_outputs, plant_names = set(plant.names("output")), set(plant.names())
    ctrl_names = set(ctrl.names())
    from_plant = [o for o in outputs
                  if o in plant_outputs or (o not in ctrl_names and o in plant_names)]
    from_ctrl = [o for o in outputs if o not in from_plant]
    for o in from_ctrl:
        ctrl.variable(o)
    return from_plant, from_ctrl


def release(instance, initialized: bool, instantiated: bool):
    """terminate (if initialized), freeInstance (if instantiated), unload the library: each
    step is attempted even if the one before failed, and a failing terminate does not mask the
    error that led here (the FMU has logged it)."""
    try:
        if initialized:
            instance.terminate()
    except Exception:
        pass
    finally:
        try:
            if instantiated:
                instance.freeInstance()
        finally:
            instance.freeLibrary()


class Slave:
    """One instantiated and initialized CS FMU.

    `start_values` (name -> value, any FMI type) are set between instantiate and
    enterInitializationMode, which is how parameters and x(0) (the plant outputs are
    initial="exact") are given. On the hot path use vrs()/buffer() once and then get/set/step,
    which call the library's ctypes functions directly.
    """

    def __init__(self, fmu, start_values: Mapping | None = None, instance_name: str | None = None):
        self.fmu = open_fmu(fmu)
        md = self.fmu.model_description
        self._initialized = self._instantiated = False
        self._slave = FMU2Slave(guid=md.guid, unzipDirectory=self.fmu.unzipdir,
                                modelIdentifier=md.coSimulation.modelIdentifier,
                                instanceName=instance_name or md.modelName)
        try:
            self._slave.instantiate(loggingOn=False)
            self._instantiated = True
            self._slave.setupExperiment(startTime=0.0)
            for name, value in (start_values or {}).items():
                self.set_value(name, value)
            self._slave.enterInitializationMode()
            self._slave.exitInitializationMode()
            self._initialized = True
        except BaseException:
            self.close()
            raise
        # The raw, typed ctypes functions (fmpy set their argtypes when loading the library);
        # calling them skips fmpy's per-call wrapper and list conversions.
        dll = self._slave.dll
        self._c = self._slave.component
        self._get_real, self._set_real = dll.fmi2GetReal, dll.fmi2SetReal
        self._do_step = dll.fmi2DoStep

    # --- convenience (not for the hot path) -------------------------------------------------
    def set_value(self, name: str, value):
        set_by_type(self._slave, self.fmu.variable(name), value)

    def get_values(self, names: Sequence[str]) -> dict:
        getters = {"Real": self._slave.getReal, "Boolean": self._slave.getBoolean,
                   "Integer": self._slave.getInteger, "Enumeration": self._slave.getInteger,
                   "String": self._slave.getString}
        out = {}
        for name in names:
            v = self.fmu.variable(name)
            out[name] = getters[v.type]([v.valueReference])[0]
        return out

    # --- hot path -------------------------------------------------------------------------
    def vrs(self, names: Sequence[str]):
        refs = [self.fmu.variable(n).valueReference for n in names]
        return (fmi2ValueReference * len(refs))(*refs)

    def get(self, vr, n: int, buf):
        status = self._get_real(self._c, vr, n, buf)
        if status != fmi2OK:
            self._fail("fmi2GetReal", status)

    def set(self, vr, n: int, buf):
        status = self._set_real(self._c, vr, n, buf)
        if status != fmi2OK:
            self._fail("fmi2SetReal", status)

    def step(self, t: float, h: float):
        status = self._do_step(self._c, t, h, fmi2True)
        if status != fmi2OK:
            self._fail(f"fmi2DoStep(t={t!r}, h={h!r})", status)

    def _fail(self, what, status):
        raise FMUError(f"{self.fmu.model_description.modelName}: {what} returned "
                       f"{_STATUS.get(status, status)}")

    def close(self):
        initialized, instantiated = self._initialized, self._instantiated
        self._initialized = self._instantiated = False
        release(self._slave, initialized, instantiated)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def buffer(n: int):
    """A ctypes double array and a numpy view of the same memory."""
    buf = (fmi2Real * n)()
    return buf, np.ctypeslib.as_array(buf)


def _n_steps(stop_time: float, step: float) -> int:
    n = int(round(stop_time / step))
    if n < 1 or not math.isclose(n * step, stop_time, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"stop_time {stop_time} is not a positive multiple of step {step}")
    return n


def _recorded_steps(n: int, record_every: int) -> list[int]:
    """Every record_every-th step, and always the last one (the metrics (46)-(47) at t_end)."""
    ks = list(range(0, n + 1, record_every))
    return ks if ks[-1] == n else ks + [n]


def _table(columns: Sequence[str], data: np.ndarray) -> np.ndarray:
    """The recording as a numpy structured array (like fmpy.simulate_fmu returns)."""
    return np.rec.fromarrays(data.T, names=list(columns)).view(np.ndarray)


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
    plant_fmu, ctrl_fmu = open_fmu(plant_fmu), open_fmu(ctrl_fmu)
    n = _n_steps(stop_time, step)
    from_plant, from_ctrl = recording_plan(plant_fmu, ctrl_fmu, outputs)
    # controller reads: the voltages first (needed every step), then what is recorded
    ctrl_read = list(VOLTAGES) + [o for o in from_ctrl if o not in VOLTAGES]

    ctrl_start = {"l1": float(l[0]), "l2": float(l[1]), **(params or {})}
    if reference is not None:
        ctrl_start["external_reference"] = True

    ks = _recorded_steps(n, record_every)
    data = np.empty((len(ks), 1 + len(from_plant) + len(from_ctrl)))
    col_plant = slice(1, 1 + len(from_plant))
    col_ctrl = slice(1 + len(from_plant), data.shape[1])
    ctrl_pick = [ctrl_read.index(o) for o in from_ctrl]

    plant = ctrl = None
    try:
        plant = Slave(plant_fmu, plant_params, "plant")
        ctrl = Slave(ctrl_fmu, ctrl_start, "controller")
        x_out, x_in = plant.vrs(STATES), ctrl.vrs(STATES)
        u_out, u_in = ctrl.vrs(ctrl_read), plant.vrs(VOLTAGES)
        rec_plant = plant.vrs(from_plant)
        ref_in = ctrl.vrs(EXTERNAL_REFERENCE)
        x_buf, _ = buffer(len(STATES))
        c_buf, c_val = buffer(len(ctrl_read))
        p_buf, p_val = buffer(max(1, len(from_plant)))
        r_buf, r_val = buffer(len(EXTERNAL_REFERENCE))
        n_read, n_plant = len(ctrl_read), len(from_plant)
        tick = max(1, n // 100)
        i = 0
        next_rec = ks[0]
        for k in range(n + 1):
            t = k * step                              # no accumulated rounding in t_k
            plant.get(x_out, 4, x_buf)                # 1. x(t_k) ...
            ctrl.set(x_in, 4, x_buf)                  #    ... into the controller
            if reference is not None:                 # 2. r(t_k) and its derivatives
                r_val[:] = reference(t)
                ctrl.set(ref_in, 6, r_buf)
            if k == next_rec:                         # 3. q(u(t_k)) (+ recorded outputs)
                ctrl.get(u_out, n_read, c_buf)
                if n_plant:
                    plant.get(rec_plant, n_plant, p_buf)
                    data[i, col_plant] = p_val[:n_plant]
                data[i, 0] = t
                data[i, col_ctrl] = c_val[ctrl_pick]
                i += 1
                next_rec = ks[i] if i < len(ks) else -1
            else:
                ctrl.get(u_out, 2, c_buf)
            plant.set(u_in, 2, c_buf)                 #    applied voltages into (36)
            if k == n:
                break
            ctrl.step(t, step)                        # 4. both advance over [t_k, t_k + h]
            plant.step(t, step)
            if progress is not None and k % tick == 0:
                progress(k / n)
    finally:
        for s in (ctrl, plant):
            if s is not None:
                s.close()
    if progress is not None:
        progress(1.0)
    return _table(["time"] + from_plant + from_ctrl, data)


def run_open_loop(fmu, inputs: Sequence[str], signal: Callable[[float], Sequence[float]],
                  stop_time: float, step: float, outputs: Sequence[str],
                  start_values: Mapping | None = None) -> np.ndarray:
    """Drive one FMU alone: at each t_k set `inputs` to signal(t_k), record `outputs`, doStep."""
    n = _n_steps(stop_time, step)
    data = np.empty((n + 1, 1 + len(outputs)))
    with Slave(fmu, start_values) as s:
        vin, vout = s.vrs(inputs), s.vrs(outputs)
        in_buf, in_val = buffer(len(inputs))
        out_buf, out_val = buffer(len(outputs))
        for k in range(n + 1):
            t = k * step
            in_val[:] = signal(t)
            s.set(vin, len(inputs), in_buf)
            s.get(vout, len(outputs), out_buf)
            data[k, 0], data[k, 1:] = t, out_val
            if k < n:
                s.step(t, step)
    return _table(["time"] + list(outputs), data)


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
