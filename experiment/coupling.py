"""The FMU wrapper and the plant-controller exchange that every master here is built on.

  open_fmu     an .fmu extracted once per process, with its modelDescription (FMI 2.0 or 3.0)
  Instance     one FMU instance, Co-Simulation or Model Exchange (FMI 2.0 or 3.0; FMI 3.0
               Co-Simulation without event mode): its lifecycle through fmpy,
               the hot path through raw ctypes prototypes of the FMU's library that take plain
               addresses of preallocated buffers, so that a call converts nothing. The FMU's
               messages are collected; a failing call is reported with the last of them.
  Exchange     the loop's two connections, x = (pitch, yaw, pitch_rate, yaw_rate) from the
               plant's outputs to the controller's inputs and q(u) = (u1, u2) from the
               controller back to the plant, as lists of FMI calls through one buffer per
               connection; a master makes them in its order
  run_cosim    the fixed-step Co-Simulation loop, in the main job's order or in libcosim's
  Recorder, recording_plan, write_csv   what the masters record and how it is written

The two orders of a communication step [t_k, t_k+1]:

  MAIN_ORDER      read x(t_k) from the plant, set it on the controller (and the external
                  reference r(t_k)), read q(u(t_k)) -- direct feedthrough, so it belongs to the
                  x just set -- and set it on the plant, step the controller, step the plant.
                  The sampled-data loop the paper implies (tests/python/reference_loop.py).
  LIBCOSIM_ORDER  set the values read after the previous step (x on the controller, u on the
                  plant), step both, read u and x. Over [t_k, t_k+1] the plant is driven by the
                  u the controller put out after its step k-1, computed from x(t_k-1): a
                  one-step delay (see libcosim_order.py for the sequence and its source).
"""
from __future__ import annotations

import atexit
import ctypes
import math
import os
import shutil
import sys
import tempfile
from ctypes import CFUNCTYPE, byref, c_bool, c_double, c_int, c_size_t, c_void_p
from typing import Callable, Iterable, Mapping, Sequence

import fmpy
import numpy as np
from fmpy.fmi2 import (FMU2Model, FMU2Slave, defaultCallbacks, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2EventInfo, fmi2ValueReference)
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.logging import addLoggerProxy

PLANT_FILE = "Helicopter2DOF.fmu"
CONTROLLER_FILE = "QuantizedAdaptiveController.fmu"

STATES = ("pitch", "yaw", "pitch_rate", "yaw_rate")          # x of eq. (1)
VOLTAGES = ("u1", "u2")                                       # q(u) of eq. (8), applied to (36)
EXTERNAL_REFERENCE = ("pitch_ref_ext", "pitch_ref_ext_d1", "pitch_ref_ext_d2",
                      "yaw_ref_ext", "yaw_ref_ext_d1", "yaw_ref_ext_d2")

STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
OK, WARNING, DISCARD = 0, 1, 2

CO_SIMULATION, MODEL_EXCHANGE = "CoSimulation", "ModelExchange"
REAL_TYPES = ("Real", "Float64")          # the FMI 2.0 and 3.0 names of a double
MAIN_ORDER, LIBCOSIM_ORDER = "main", "libcosim"


class FMUError(RuntimeError):
    """An FMI call returned something worse than fmi2Warning."""


# --- extracted FMUs ----------------------------------------------------------------------
class ExtractedFMU:
    """An FMU unzipped once, with its model description; reused by every run in a process."""

    def __init__(self, path: str, unzipdir: str, model_description):
        self.path, self.unzipdir, self.model_description = path, unzipdir, model_description
        self._by_name = {v.name: v for v in model_description.modelVariables}
        self.fmi_version = model_description.fmiVersion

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
        return float(v.start) if v.type in REAL_TYPES else v.start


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
        if md.fmiVersion not in ("2.0", "3.0"):
            raise FMUError(f"{path}: expected an FMI 2.0 or 3.0 FMU, found {md.fmiVersion}")
        _EXTRACTED[key] = ExtractedFMU(path, unzipdir, md)
    return _EXTRACTED[key]


# --- instances ---------------------------------------------------------------------------
class Buffer:
    """A ctypes double array, its address and a numpy view of the same memory."""

    def __init__(self, n: int):
        self.n = n
        self.c = (c_double * max(n, 1))()
        self.addr = ctypes.addressof(self.c)
        self.np = np.ctypeslib.as_array(self.c)[:n]


class VRs:
    """Value references as a ctypes array and its address."""

    def __init__(self, refs: Sequence[int]):
        self.n = len(refs)
        self.c = (fmi2ValueReference * max(self.n, 1))(*refs)
        self.addr = ctypes.addressof(self.c)


# Raw prototypes: component and arrays as plain addresses (ints), so that calls convert nothing.
_P_VALUES = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)  # fmi2Get/SetReal
_P_DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)
_P_SET_TIME = CFUNCTYPE(c_int, c_void_p, c_double)
_P_ARRAY = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t)            # states, derivatives, ...
_P_COMPONENT = CFUNCTYPE(c_int, c_void_p)                             # enter*Mode
_P_EVENT = CFUNCTYPE(c_int, c_void_p, c_void_p)                       # fmi2NewDiscreteStates
_P_COMPLETED = CFUNCTYPE(c_int, c_void_p, c_int, c_void_p, c_void_p)
# FMI 3.0: fmi3Get/SetFloat64 take nValues after the array, fmi3DoStep four out-arguments.
_P_VALUES3 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p, c_size_t)
_P_DO_STEP3 = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_bool, c_void_p, c_void_p, c_void_p,
                        c_void_p)
_P_UPDATE3 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_void_p, c_void_p, c_void_p, c_void_p, c_void_p)
_P_COMPLETED3 = CFUNCTYPE(c_int, c_void_p, c_bool, c_void_p, c_void_p)
_P_CLOCK3 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)      # fmi3SetClock
_P_INTERVAL3 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p, c_void_p)


# The fmi3 function that stands behind each FMI 2.0 call of Instance, where the name differs.
_FMI3_NAMES = {"GetReal": "GetFloat64", "SetReal": "SetFloat64",
               "GetDerivatives": "GetContinuousStateDerivatives",
               "NewDiscreteStates": "UpdateDiscreteStates"}


class Instance:
    """One instantiated FMU, of either interface; `model` is fmpy's FMU2Slave / FMU2Model, or
    for an FMI 3.0 FMU its FMU3Slave (Co-Simulation without event mode: the plain loop).

    The phases are the caller's (initialize() does the usual sequence in one go), so that a
    master can reproduce another importer's calls. get_real, set_real and, per interface,
    do_step or the Model Exchange functions are the library's own, called with addresses; for
    FMI 3.0, get_real, set_real and do_step take the FMI 2.0 arguments and pass on the
    fmi3 functions' own (nValues = the number of references, the step's out-arguments).
    """

    def __init__(self, fmu, interface: str = CO_SIMULATION, instance_name: str | None = None,
                 logging_on: bool = False, echo_log: bool = False):
        self.fmu = open_fmu(fmu)
        md = self.fmu.model_description
        kind = md.coSimulation if interface == CO_SIMULATION else md.modelExchange
        if kind is None:
            raise FMUError(f"{self.fmu.path} does not provide {interface}")
        self.interface = interface
        self.name = instance_name or md.modelName
        self.messages: list[tuple[str, str, str]] = []
        self._echo = echo_log
        self._instantiated = self._initialized = False
        self.fmi3 = self.fmu.fmi_version == "3.0"
        if self.fmi3:
            self._instantiate3(md, kind, logging_on)
            return
        cls = FMU2Slave if interface == CO_SIMULATION else FMU2Model
        self.model = cls(guid=md.guid, unzipDirectory=self.fmu.unzipdir,
                         modelIdentifier=kind.modelIdentifier, instanceName=self.name)
        # our own logger, to quote the FMU's message in the error (fmpy's proxy formats the
        # "%s" arguments); fmpy's memory callbacks, though the FMUs declare
        # canNotUseMemoryManagementFunctions
        self._callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(self._callbacks))
        try:
            self.model.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        except BaseException:
            self.model.freeLibrary()
            raise
        self._instantiated = True
        comp = self.model.component       # fmpy keeps the c_void_p result: an int
        self.c = comp if isinstance(comp, int) else ctypes.cast(comp, c_void_p).value
        dll = self.model.dll

        def raw(proto, name):
            return proto((name, dll))
        self.get_real = raw(_P_VALUES, "fmi2GetReal")
        self.set_real = raw(_P_VALUES, "fmi2SetReal")
        if interface == CO_SIMULATION:
            self.do_step = raw(_P_DO_STEP, "fmi2DoStep")
            return
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        self.state_names = [d.variable.derivative.name for d in md.derivatives]
        self.needs_completed_step = bool(kind.needsCompletedIntegratorStep)
        self.set_time = raw(_P_SET_TIME, "fmi2SetTime")
        self.set_states = raw(_P_ARRAY, "fmi2SetContinuousStates")
        self.get_states = raw(_P_ARRAY, "fmi2GetContinuousStates")
        self.get_derivatives = raw(_P_ARRAY, "fmi2GetDerivatives")
        self.get_indicators = raw(_P_ARRAY, "fmi2GetEventIndicators")
        self.get_nominals = raw(_P_ARRAY, "fmi2GetNominalsOfContinuousStates")
        self.enter_event_mode = raw(_P_COMPONENT, "fmi2EnterEventMode")
        self.enter_continuous_mode = raw(_P_COMPONENT, "fmi2EnterContinuousTimeMode")
        self.new_discrete_states = raw(_P_EVENT, "fmi2NewDiscreteStates")
        self.completed_step = raw(_P_COMPLETED, "fmi2CompletedIntegratorStep")
        self.event_info = fmi2EventInfo()
        self.event_info_addr = ctypes.addressof(self.event_info)

    def _instantiate3(self, md, kind, logging_on: bool):
        cs = self.interface == CO_SIMULATION
        cls = FMU3Slave if cs else FMU3Model
        self.model = cls(guid=md.guid, unzipDirectory=self.fmu.unzipdir,
                         modelIdentifier=kind.modelIdentifier, instanceName=self.name)
        try:
            if cs:
                self.model.instantiate(loggingOn=logging_on, eventModeUsed=False,
                                       logMessage=self._log3)
            else:
                self.model.instantiate(loggingOn=logging_on, logMessage=self._log3)
        except BaseException:
            self.model.freeLibrary()
            raise
        self._instantiated = True
        self._experiment = (None, 0.0, None)
        comp = self.model.component
        self.c = comp if isinstance(comp, int) else ctypes.cast(comp, c_void_p).value
        dll = self.model.dll
        get3 = _P_VALUES3(("fmi3GetFloat64", dll))
        set3 = _P_VALUES3(("fmi3SetFloat64", dll))
        step3 = _P_DO_STEP3(("fmi3DoStep", dll))
        # eventHandlingNeeded, terminateSimulation, earlyReturn; lastSuccessfulTime
        flags, last = (c_bool * 3)(), c_double()
        f0 = ctypes.addressof(flags)
        f1, f2, f_last = f0 + 1, f0 + 2, ctypes.addressof(last)
        self.step_flags, self.last_successful_time = flags, last
        self.get_real = lambda c, vrs, n, values: get3(c, vrs, n, values, n)
        self.set_real = lambda c, vrs, n, values: set3(c, vrs, n, values, n)
        self.do_step = lambda c, t, h, no_prior: step3(c, t, h, bool(no_prior), f0, f1, f2, f_last)
        if not cs:
            self._model_exchange3(md, kind, dll)

    def _model_exchange3(self, md, kind, dll):
        """The FMI 2.0 Model Exchange calls of this class on the fmi3 functions. What FMI 3.0
        adds is a time-based input Clock (the controller's sample clock): the importer, not the
        FMU, schedules its ticks, from the interval the FMU gives in fmi3GetIntervalDecimal.
        new_discrete_states reports the next tick as the next event time, so that a master of
        FMI 2.0 time events schedules the ticks; tick_clocks(t) activates the clock at one."""
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        self.state_names = [d.variable.derivative.name for d in md.derivatives]
        self.needs_completed_step = bool(kind.needsCompletedIntegratorStep)
        self.set_time = _P_SET_TIME(("fmi3SetTime", dll))
        self.set_states = _P_ARRAY(("fmi3SetContinuousStates", dll))
        self.get_states = _P_ARRAY(("fmi3GetContinuousStates", dll))
        self.get_derivatives = _P_ARRAY(("fmi3GetContinuousStateDerivatives", dll))
        self.get_indicators = _P_ARRAY(("fmi3GetEventIndicators", dll))
        self.get_nominals = _P_ARRAY(("fmi3GetNominalsOfContinuousStates", dll))
        self.enter_event_mode = _P_COMPONENT(("fmi3EnterEventMode", dll))
        self.enter_continuous_mode = _P_COMPONENT(("fmi3EnterContinuousTimeMode", dll))
        completed3 = _P_COMPLETED3(("fmi3CompletedIntegratorStep", dll))
        # the fmi3Boolean results land in the low byte of the caller's zeroed C ints
        self.completed_step = lambda c, no_prior, enter, term: completed3(c, bool(no_prior),
                                                                          enter, term)
        update3 = _P_UPDATE3(("fmi3UpdateDiscreteStates", dll))
        flags, next_time = (c_bool * 5)(), c_double()
        f = [ctypes.addressof(flags) + i for i in range(5)]
        f_next = ctypes.addressof(next_time)
        self.event_info = fmi2EventInfo()
        self.event_info_addr = ctypes.addressof(self.event_info)

        def new_discrete_states(c, _info_addr):
            status = update3(c, *f, f_next)
            info = self.event_info
            (info.newDiscreteStatesNeeded, info.terminateSimulation,
             info.nominalsOfContinuousStatesChanged, info.valuesOfContinuousStatesChanged) = \
                (int(flags[0]), int(flags[1]), int(flags[2]), int(flags[3]))
            times = ([next_time.value] if flags[4] else []) + \
                ([self._clock_next] if self._clock_interval else [])
            info.nextEventTimeDefined = int(bool(times))
            info.nextEventTime = min(times) if times else 0.0
            return status
        self.new_discrete_states = new_discrete_states
        clocks = [v for v in md.modelVariables if v.type == "Clock" and v.causality == "input"]
        if len(clocks) > 1:
            raise FMUError(f"{self.fmu.path}: more than one input clock")
        self._clock = VRs([clocks[0].valueReference]) if clocks else None
        self._set_clock = _P_CLOCK3(("fmi3SetClock", dll))
        self._get_interval = _P_INTERVAL3(("fmi3GetIntervalDecimal", dll))
        self._clock_interval = None
        self._clock_t0 = self._clock_next = 0.0
        self._clock_k = 0

    def start_clocks(self, t0: float):
        """After initialization (Event Mode): the input clock's interval, first tick at t0 (its
        shift is 0). fmi3Discard (the controller's continuous mode, sample_period = 0, says so
        in its message) means the clock does not tick in this run."""
        if not self.fmi3 or self._clock is None:
            return
        interval, qualifier = c_double(), c_int()
        status = self._get_interval(self.c, self._clock.addr, 1, ctypes.addressof(interval),
                                    ctypes.addressof(qualifier))
        if status != DISCARD:
            self.check(status, "fmi3GetIntervalDecimal")
        ticks = status != DISCARD and interval.value > 0
        self._clock_interval = interval.value if ticks else None
        self._clock_t0, self._clock_k, self._clock_next = t0, 0, t0

    def tick_clocks(self, t: float, eps: float):
        """In Event Mode at t: activate the input clock if t is its next tick."""
        if not self.fmi3 or not self._clock_interval or abs(t - self._clock_next) > eps:
            return
        active = c_bool(True)
        self.check(self._set_clock(self.c, self._clock.addr, 1, ctypes.addressof(active)),
                   f"fmi3SetClock(t = {t!r})")
        self._clock_k += 1
        self._clock_next = self._clock_t0 + self._clock_k * self._clock_interval

    def _log3(self, env, status, category, message):
        self._log(env, None, status, category, message)

    def _log(self, env, instance_name, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode() if category else ""
        self.messages.append((STATUS.get(status, str(status)), cat, text))
        if self._echo:
            print(f"[{self.name} {STATUS.get(status, status)}] {text}", file=sys.stderr)

    def last_message(self) -> str:
        return next((m[2] for m in reversed(self.messages) if m[0] != "OK"), "")

    # --- lifecycle (fmpy raises FMICallException when one of these fails) -----------------
    def setup(self, start_time: float = 0.0, stop_time: float | None = None, tolerance=None):
        if self.fmi3:           # FMI 3.0 passes the experiment to fmi3EnterInitializationMode
            self._experiment = (tolerance, start_time, stop_time)
        else:
            self.model.setupExperiment(tolerance=tolerance, startTime=start_time, stopTime=stop_time)

    def enter_initialization(self):
        if self.fmi3:
            tolerance, start, stop = self._experiment
            self.model.enterInitializationMode(tolerance=tolerance, startTime=start, stopTime=stop)
        else:
            self.model.enterInitializationMode()

    def exit_initialization(self):
        self.model.exitInitializationMode()
        self._initialized = True

    def initialize(self, start_values: Mapping | None = None, start_time: float = 0.0,
                   stop_time: float | None = None, tolerance=None, exit: bool = True):
        """setupExperiment, the start values (parameters, x(0) of the plant), enter and (with
        `exit`) exit initialization mode."""
        self.setup(start_time, stop_time, tolerance)
        for name, value in (start_values or {}).items():
            self.set_value(name, value)
        self.enter_initialization()
        if exit:
            self.exit_initialization()

    def close(self):
        """terminate (if initialized), free the instance (if instantiated), unload the library:
        each is attempted even if the one before failed, and a failing terminate does not mask
        the error that led here (the FMU has logged it)."""
        initialized, instantiated = self._initialized, self._instantiated
        self._initialized = self._instantiated = False
        try:
            if initialized:
                self.model.terminate()
        except Exception:
            pass
        finally:
            try:
                if instantiated:
                    # not fmpy's freeInstance(): it unloads the library too, and a second
                    # unload would drop another instance's reference to it
                    if self.fmi3:
                        self.model.fmi3FreeInstance(self.model.component)
                    else:
                        self.model.fmi2FreeInstance(self.model.component)
            finally:
                self.model.freeLibrary()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- values ----------------------------------------------------------------------------
    def set_value(self, name: str, value):
        """One variable through fmpy's typed setter (not the hot path)."""
        variable = self.fmu.variable(name)
        vr = [variable.valueReference]
        if variable.type == "Float64":
            self.model.setFloat64(vr, [float(value)])
        elif variable.type == "Real":
            self.model.setReal(vr, [float(value)])
        elif variable.type == "Boolean":
            self.model.setBoolean(vr, [bool(value)])
        elif variable.type in ("Integer", "Enumeration"):
            self.model.setInteger(vr, [int(value)])
        else:
            self.model.setString(vr, [str(value)])

    def get_values(self, names: Sequence[str]) -> dict:
        if self.fmi3:
            getters = {"Float64": self.model.getFloat64, "Boolean": self.model.getBoolean}
        else:
            getters = {"Real": self.model.getReal, "Boolean": self.model.getBoolean,
                       "Integer": self.model.getInteger, "Enumeration": self.model.getInteger,
                       "String": self.model.getString}
        out = {}
        for name in names:
            v = self.fmu.variable(name)
            out[name] = getters[v.type]([v.valueReference])[0]
        return out

    def vrs(self, names: Sequence[str], real: bool = False) -> VRs:
        if real:
            for n in names:
                if self.fmu.variable(n).type not in REAL_TYPES:
                    raise TypeError(f"{self.name}: {n} is not a Real")
        return VRs([self.fmu.variable(n).valueReference for n in names])

    def fail(self, what: str, status: int) -> FMUError:
        last = self.last_message()
        return FMUError(f"{self.name}: {what} returned {STATUS.get(status, status)}"
                        + (f": {last}" if last else ""))

    def check(self, status: int, what: str):
        if status > WARNING:
            raise self.fail(what, status)

    def fn(self, name: str) -> str:
        """The function the call `name` (FMI 2.0's, without the prefix) makes in this FMU's
        version, for messages: fn("GetReal") is fmi2GetReal or fmi3GetFloat64."""
        return f"fmi3{_FMI3_NAMES.get(name, name)}" if self.fmi3 else f"fmi2{name}"

    def get(self, vrs: VRs, buf: Buffer):
        self.check(self.get_real(self.c, vrs.addr, vrs.n, buf.addr), self.fn("GetReal"))

    def set(self, vrs: VRs, buf: Buffer):
        self.check(self.set_real(self.c, vrs.addr, vrs.n, buf.addr), self.fn("SetReal"))

    def step(self, t: float, h: float):
        self.check(self.do_step(self.c, t, h, 1), f"{self.fn('DoStep')}(t={t!r}, h={h!r})")


def slave(fmu, start_values: Mapping | None = None, instance_name: str | None = None) -> Instance:
    """A Co-Simulation instance, initialized with `start_values` (any FMI type)."""
    instance = Instance(fmu, CO_SIMULATION, instance_name)
    try:
        instance.initialize(start_values)
    except BaseException:
        instance.close()
        raise
    return instance


# --- calls and the exchange --------------------------------------------------------------
class Call:
    """One FMI call with fixed arguments, and who makes it, for the message when it fails.
    Buffer and VRs arguments are passed as their addresses and kept alive here."""
    __slots__ = ("instance", "name", "fn", "args", "_keep")

    def __init__(self, instance: Instance, name: str, fn, *args):
        self.instance, self.name, self.fn, self._keep = instance, name, fn, args
        self.args = tuple(a.addr if isinstance(a, (Buffer, VRs)) else a for a in args)


def run_calls(calls: Sequence[Call]) -> int:
    """Make the calls; their statuses or-ed (above fmi2Warning: one failed, see checked)."""
    s = 0
    for call in calls:
        s |= call.fn(*call.args)
    return s


def checked(calls: Sequence[Call], context: str = ""):
    """Make the calls; the first that fails raises, with its name."""
    for call in calls:
        status = call.fn(*call.args)
        if status > WARNING:
            raise call.instance.fail(call.name + context, status)


class Exchange:
    """x: plant outputs -> controller inputs, u: controller outputs -> plant inputs.

    Each connection goes through one buffer, so what is set is what was read last; that is also
    libcosim's transfer of the outputs into the pending inputs. The reads come in two lengths:
    the connected values only, or followed by the names a Recorder records (`plant_extra`,
    `ctrl_extra`). `reference`: the controller's external reference, set with x from `r`.
    """

    def __init__(self, plant: Instance, ctrl: Instance, plant_extra: Sequence[str] = (),
                 ctrl_extra: Sequence[str] = (), reference: bool = False):
        nx, nu = len(STATES), len(VOLTAGES)
        x_out = plant.vrs(list(STATES) + list(plant_extra))
        u_out = ctrl.vrs(list(VOLTAGES) + list(ctrl_extra))
        x_in, u_in = ctrl.vrs(STATES), plant.vrs(VOLTAGES)
        self.x, self.u = Buffer(x_out.n), Buffer(u_out.n)
        self.x_values, self.u_values = self.x.np[:nx], self.u.np[:nu]
        get_p, set_p = plant.fn("GetReal"), plant.fn("SetReal")
        get_c, set_c = ctrl.fn("GetReal"), ctrl.fn("SetReal")
        get_x = Call(plant, f"{get_p}(x)", plant.get_real, plant.c, x_out, nx, self.x)
        get_x_rec = Call(plant, f"{get_p}(x and recorded)", plant.get_real, plant.c, x_out,
                         x_out.n, self.x)
        set_x = Call(ctrl, f"{set_c}(x)", ctrl.set_real, ctrl.c, x_in, nx, self.x)
        get_u = Call(ctrl, f"{get_c}(u)", ctrl.get_real, ctrl.c, u_out, nu, self.u)
        get_u_rec = Call(ctrl, f"{get_c}(u and recorded)", ctrl.get_real, ctrl.c, u_out,
                         u_out.n, self.u)
        set_u = Call(plant, f"{set_p}(u)", plant.set_real, plant.c, u_in, nu, self.u)
        set_r = []
        self.r = None
        if reference:
            self.r = Buffer(len(EXTERNAL_REFERENCE))
            set_r = [Call(ctrl, f"{set_c}(reference)", ctrl.set_real, ctrl.c,
                          ctrl.vrs(EXTERNAL_REFERENCE), self.r.n, self.r)]
        # the main order: x, then the u that belongs to it
        self.to_controller = [get_x, set_x] + set_r
        self.to_plant = [get_u, set_u]
        self.main = self.to_controller + self.to_plant
        self.main_recording = [get_x_rec, set_x] + set_r + [get_u_rec, set_u]
        # libcosim's order: the inputs before a step, the outputs after it
        self.write = [set_x] + set_r + [set_u]
        self.read = [get_u, get_x]
        self.read_recording = [get_u_rec, get_x_rec]


def recording_plan(plant: ExtractedFMU, ctrl: ExtractedFMU, outputs: Iterable[str]):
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


def table(columns: Sequence[str], data: np.ndarray) -> np.ndarray:
    """A recording as a numpy structured array (like fmpy.simulate_fmu returns)."""
    return np.rec.fromarrays(data.T, names=list(columns)).view(np.ndarray)


class Recorder:
    """Rows of time, the plant's recorded names, the controller's, taken from an Exchange's
    buffers right after one of its recording reads."""

    def __init__(self, exchange: Exchange, from_plant: Sequence[str], from_ctrl: Sequence[str],
                 capacity: int = 1024):
        self.columns = ["time"] + list(from_plant) + list(from_ctrl)
        self._x = exchange.x.np[len(STATES):]
        self._u = exchange.u.np[len(VOLTAGES):]
        self._plant_cols = slice(1, 1 + len(from_plant))
        self._ctrl_cols = slice(1 + len(from_plant), len(self.columns))
        self._data = np.empty((max(1, capacity), len(self.columns)))
        self.rows = 0

    def add(self, t: float):
        if self.rows == len(self._data):
            self._data = np.concatenate([self._data, np.empty_like(self._data)])
        row = self._data[self.rows]
        row[0] = t
        row[self._plant_cols] = self._x
        row[self._ctrl_cols] = self._u
        self.rows += 1

    def last_time(self) -> float | None:
        return float(self._data[self.rows - 1, 0]) if self.rows else None

    def table(self) -> np.ndarray:
        return table(self.columns, self._data[:self.rows])


def write_csv(path: str, result: np.ndarray, digits: int):
    """A recording as CSV with a header line, `digits` significant digits."""
    names = result.dtype.names
    data = np.column_stack([result[n] for n in names]) if len(result) else \
        np.empty((0, len(names)))
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="",
               fmt=f"%.{digits}g")


# --- the Co-Simulation loop --------------------------------------------------------------
def clock(order: str, stop_time: float, step: float):
    """Number of steps, t_k and the step size h_k handed to fmi2DoStep. The main job: t_k = k h
    and h itself. libcosim counts integer nanoseconds: t_k = k h_ns / 1e9 and h_k = t_k+1 - t_k
    (not a constant), reproduced so that the FMUs see bit-identical arguments."""
    if order == MAIN_ORDER:
        n = int(round(stop_time / step))
        if n < 1 or not math.isclose(n * step, stop_time, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"stop_time {stop_time} is not a positive multiple of step {step}")
        return n, (lambda k: k * step), (lambda k: step)
    if order != LIBCOSIM_ORDER:
        raise ValueError(f"unknown order {order!r}")
    step_ns = int(round(step * 1e9))
    if step_ns <= 0 or not math.isclose(step_ns, step * 1e9, rel_tol=0, abs_tol=1e-6):
        raise ValueError(f"step {step} is not a whole number of nanoseconds")
    n = int(round(stop_time * 1e9)) // step_ns
    if n < 1 or n * step_ns != int(round(stop_time * 1e9)):
        raise ValueError(f"stop_time {stop_time} is not a positive multiple of step {step}")

    def t(k):
        return (k * step_ns) / 1e9
    return n, t, (lambda k: t(k + 1) - t(k))


def recorded_steps(n: int, record_every: int) -> list[int]:
    """Every record_every-th step, and always the last one (the metrics (46)-(47) at t_end)."""
    ks = list(range(0, n + 1, record_every))
    return ks if ks[-1] == n else ks + [n]


def _real_parameters(instance: Instance, params: Mapping) -> list[Call]:
    """The parameters as one fmi2SetReal / fmi3SetFloat64, as libcosim sets an SSP parameter
    set."""
    if not params:
        return []
    names = list(params)
    vrs, buf = instance.vrs(names, real=True), Buffer(len(names))
    buf.np[:] = [float(params[n]) for n in names]
    return [Call(instance, instance.fn("SetReal") + "(parameters)", instance.set_real, instance.c,
                 vrs, vrs.n, buf)]


def _initialize_libcosim(plant: Instance, ctrl: Instance, ex: Exchange, ctrl_params: Mapping,
                         plant_params: Mapping):
    """libcosim's initialization (libcosim_order.py has the sequence and its source): each
    phase ends with every unit's outputs read, the controller first."""
    parameters = _real_parameters(ctrl, ctrl_params) + _real_parameters(plant, plant_params)
    checked(parameters)                          # in the instantiated state
    for unit in (ctrl, plant):
        unit.setup()
        unit.enter_initialization()
    checked(ex.read_recording)
    checked(parameters)                          # iteration 1: the parameter sets again
    checked(ex.read_recording)
    checked(ex.write)                            # iteration 2: the outputs transferred
    checked(ex.read_recording)
    checked(ex.write)                            # start
    for unit in (ctrl, plant):
        unit.exit_initialization()
    checked(ex.read_recording)


def run_cosim(plant_fmu, ctrl_fmu, order: str = MAIN_ORDER, stop_time: float = 50.0,
              step: float = 1e-3, ctrl_start: Mapping | None = None,
              plant_start: Mapping | None = None, outputs: Iterable[str] = STATES,
              record_every: int = 1, progress: Callable[[float], None] | None = None,
              reference: Callable[[float], Sequence[float]] | None = None) -> np.ndarray:
    """Co-simulate plant and controller from t = 0 to stop_time in `order` (see the module).

    ctrl_start, plant_start  start values; the main order sets them (any FMI type) between
                 fmi2SetupExperiment and fmi2EnterInitializationMode, libcosim's (Real only)
                 as SSP parameter sets
    outputs      names to record: plant outputs from the plant, the rest from the controller
                 (then the plant, e.g. its calculated parameters), at every record_every-th
                 communication point and the last: in the main order the values at t_k after
                 the exchange, in libcosim's those read after the step to t_k (and after
                 fmi2ExitInitializationMode for t = 0), i.e. what libcosim's observers see
    progress     called with the completed fraction, about every 1 %
    reference    t -> the six EXTERNAL_REFERENCE values, set with x (main order only)
    Returns a structured array with 'time' and one field per output.
    """
    if reference is not None and order != MAIN_ORDER:
        raise ValueError("an external reference is set in the main order only")
    plant_fmu, ctrl_fmu = open_fmu(plant_fmu), open_fmu(ctrl_fmu)
    n, time_at, step_at = clock(order, stop_time, step)
    from_plant, from_ctrl = recording_plan(plant_fmu, ctrl_fmu, outputs)
    ks = recorded_steps(n, record_every)
    main = order == MAIN_ORDER

    plant = ctrl = None
    try:
        plant = Instance(plant_fmu, CO_SIMULATION, "plant")
        ctrl = Instance(ctrl_fmu, CO_SIMULATION, "controller")
        ex = Exchange(plant, ctrl, from_plant, from_ctrl, reference is not None)
        recorder = Recorder(ex, from_plant, from_ctrl, capacity=len(ks))
        if main:
            plant.initialize(plant_start)
            ctrl.initialize(ctrl_start)
        else:
            _initialize_libcosim(plant, ctrl, ex, ctrl_start or {}, plant_start or {})
        tick = max(1, n // 100)
        i_rec, next_rec = 0, ks[0]
        # at the top of step k the exchange's buffers hold what is seen at t_k
        for k in range(n + 1):
            t = time_at(k)
            recording = k == next_rec
            if main:
                if reference is not None:
                    ex.r.np[:] = reference(t)
                checked(ex.main_recording if recording else ex.main)
            if recording:
                recorder.add(t)
                i_rec += 1
                next_rec = ks[i_rec] if i_rec < len(ks) else -1
            if k == n:
                break
            if not main:
                checked(ex.write)
            h = step_at(k)
            ctrl.step(t, h)
            plant.step(t, h)
            if not main:
                checked(ex.read_recording if k + 1 == next_rec else ex.read)
            if progress is not None and k % tick == 0:
                progress(k / n)
    finally:
        for s in (ctrl, plant):
            if s is not None:
                s.close()
    if progress is not None:
        progress(1.0)
    return recorder.table()
