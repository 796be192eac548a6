"""A Model Exchange master for the paper's closed loop: plant + controller, one ODE.

Both FMUs are instantiated as FMI 2.0 Model Exchange models (fmpy's low-level FMU2Model) and
their continuous states are stacked into one vector, [plant (4), controller (11)], which a real
ODE solver integrates: scipy's explicit Runge-Kutta pairs with error control and dense output,
RK45 (Dormand-Prince 5(4)) where the steps are short anyway, DOP853 (8(5,3)) otherwise. The
master, not the solver, owns the events:

* time events: the earliest nextEventTime announced by fmi2NewDiscreteStates (the controller's
  samples in its sampled mode); the solver is stopped exactly there (t_bound) and restarted
  after the event;
* state events: after every accepted step the event indicators are evaluated; if one changed
  its domain (z > 0 versus z <= 0, FMI 2.0 section 3.1) the crossing is located on the dense
  output (CVODE's secant/Illinois bracketing), and the event is handled at the bracket end
  *past* the crossing, so the FMU sees the indicator on its new side. Indicators are looked at
  only at step ends, hence max_step (see CONTINUOUS_MAX_STEP);
* fmi2NewDiscreteStates is iterated, for both FMUs and the values exchanged between them, until
  neither needs another iteration and nothing exchanged changed; terminateSimulation and
  fmi2Discard end the run cleanly (reported in the stats, the instances are terminated).

Coupling order at every evaluation (derivatives, event indicators, events, recording): set time
and states on both, read the plant outputs x (eq. 1) and set them as the controller inputs
*first*, then read the controller's u1, u2 (direct feedthrough) and set them on the plant, then
read derivatives / indicators / outputs. This is the order of experiment/cosim.py.

Why one-step methods and not CVode (fmpy.sundials.CVodeSolver, BDF): the sampled mode restarts
the integration every sample period (the plant input jumps). A multistep method restarts at
order 1 with a tiny step: at rtol = 1e-10 fmpy's CVode needs 31.5 right-hand sides per 1 ms
sample (1 s of the loop: 0.83 s wall, pitch 5e-8 rad off the CS loop); a one-step method
restarts with the previous step size and covers a sample in one step: RK45 7 right-hand sides
(0.18 s), DOP853 13 (0.23 s), both within 3e-13 rad of the CS loop.

Speed: the right-hand side makes 10 FMI calls (5.6 us in all); they go through private ctypes
prototypes of the FMU libraries that take raw addresses of preallocated buffers (no per-call
conversion), and their statuses are or-ed and checked once. What remains is scipy's per-step
overhead (about 60 us) and its solver construction at every restart (about 20 us).
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import sys
import time as _time
from ctypes import CFUNCTYPE, byref, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
from fmpy.fmi2 import (FMU2Model, defaultCallbacks, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2EventInfo, fmi2ValueReference)
from fmpy.logging import addLoggerProxy
from scipy.integrate import DOP853, RK45

from experiment import cosim
from experiment.cosim import DEFAULT_OUTPUTS, STATES, VOLTAGES, FMUError, open_fmu

METHODS = {"DOP853": DOP853, "RK45": RK45}

_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
OK, DISCARD = 0, 2
# Default largest step in continuous mode with quantization. With the paper's scenario (l = 1,
# hysteresis 0.01 V, 10 s) and max_step = inf, 136 of 1887 switches are missed (the indicator
# dips through zero and back within one long step) and z_track is off by 0.6 %; max_step = 10 ms
# still misses 2; 3 ms, 1 ms and 0.5 ms give the same 1887 switches and z_track to 8 digits.
CONTINUOUS_MAX_STEP = 1e-3
# method="auto": RK45 when events or max_step bound the steps to this or less, else DOP853.
# Sampled mode, 1 ms, l = 1, 10 s: RK45 7 rhs per sample (one step), 1.38 s; DOP853 13 rhs
# per sample, 2.00 s; both within 2.4e-13 rad of the CS loop. A smooth loop with unbounded
# steps (l = 0, 20 s, rtol 1e-10, the same ODE in scipy): DOP853 3698 rhs, RK45 5354.
AUTO_RK45_BELOW = 1e-2

# Raw prototypes: component and arrays as plain addresses (ints), so that calls convert nothing.
_P_SET_TIME = CFUNCTYPE(c_int, c_void_p, c_double)
_P_ARRAY = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t)            # states, derivatives, ...
_P_VALUES = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)  # fmi2Get/SetReal
_P_COMPONENT = CFUNCTYPE(c_int, c_void_p)                             # enter*Mode
_P_EVENT = CFUNCTYPE(c_int, c_void_p, c_void_p)                       # fmi2NewDiscreteStates


class MEError(FMUError):
    """An FMI call of the Model Exchange loop failed."""


class _Buffer:
    """A ctypes double array, its address and a numpy view of the same memory."""

    def __init__(self, n: int):
        self.c = (c_double * max(n, 1))()
        self.addr = ctypes.addressof(self.c)
        self.np = np.ctypeslib.as_array(self.c)[:n]


class _VRs:
    def __init__(self, refs: Sequence[int]):
        self.c = (fmi2ValueReference * max(len(refs), 1))(*refs)
        self.addr = ctypes.addressof(self.c)
        self.n = len(refs)


class MEModel:
    """One FMU instantiated for Model Exchange, with raw access to its FMI functions.

    The instance is created and brought to Initialization Mode here (setupExperiment, start
    values, enterInitializationMode); exit_initialization() and the event iteration are the
    master's job. Messages of the FMU are collected in `messages` (status, category, text).
    """

    def __init__(self, fmu, start_values: Mapping | None = None, instance_name: str | None = None,
                 start_time: float = 0.0, stop_time: float | None = None, tolerance=None,
                 logging_on: bool = False, echo_log: bool = False):
        self.fmu = open_fmu(fmu)
        md = self.fmu.model_description
        if md.modelExchange is None:
            raise MEError(f"{self.fmu.path} does not provide Model Exchange")
        self.name = instance_name or md.modelName
        self.messages: list[tuple[str, str, str]] = []
        self._echo = echo_log
        self._instantiated = self._initialized = False
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        self.state_names = [d.variable.derivative.name for d in md.derivatives]
        self.needs_completed_step = bool(md.modelExchange.needsCompletedIntegratorStep)
        self.model = FMU2Model(guid=md.guid, unzipDirectory=self.fmu.unzipdir,
                               modelIdentifier=md.modelExchange.modelIdentifier,
                               instanceName=self.name)
        # our own logger (fmpy's proxy formats the "%s" arguments); the memory callbacks are
        # fmpy's, though the FMUs declare canNotUseMemoryManagementFunctions
        self._callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(self._callbacks))
        try:
            self.model.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
            self._instantiated = True
            self.model.setupExperiment(tolerance=tolerance, startTime=start_time,
                                       stopTime=stop_time)
            for name, value in (start_values or {}).items():
                self.set_value(name, value)
            self.model.enterInitializationMode()
        except BaseException:
            self.close()
            raise
        comp = self.model.component       # fmpy keeps the c_void_p result: an int
        self.c = comp if isinstance(comp, int) else ctypes.cast(comp, c_void_p).value
        dll = self.model.dll

        def raw(proto, name):
            return proto((name, dll))
        self.set_time = raw(_P_SET_TIME, "fmi2SetTime")
        self.set_states = raw(_P_ARRAY, "fmi2SetContinuousStates")
        self.get_states = raw(_P_ARRAY, "fmi2GetContinuousStates")
        self.get_derivatives = raw(_P_ARRAY, "fmi2GetDerivatives")
        self.get_indicators = raw(_P_ARRAY, "fmi2GetEventIndicators")
        self.get_nominals = raw(_P_ARRAY, "fmi2GetNominalsOfContinuousStates")
        self.get_real = raw(_P_VALUES, "fmi2GetReal")
        self.set_real = raw(_P_VALUES, "fmi2SetReal")
        self.enter_event_mode = raw(_P_COMPONENT, "fmi2EnterEventMode")
        self.enter_continuous_mode = raw(_P_COMPONENT, "fmi2EnterContinuousTimeMode")
        self.new_discrete_states = raw(_P_EVENT, "fmi2NewDiscreteStates")
        self.completed_step = CFUNCTYPE(c_int, c_void_p, c_int, c_void_p, c_void_p)(
            ("fmi2CompletedIntegratorStep", dll))
        self.event_info = fmi2EventInfo()
        self.event_info_addr = ctypes.addressof(self.event_info)

    def _log(self, env, instance_name, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode() if category else ""
        self.messages.append((_STATUS.get(status, str(status)), cat, text))
        if self._echo:
            print(f"[{self.name} {_STATUS.get(status, status)}] {text}", file=sys.stderr)

    def vrs(self, names: Sequence[str]) -> _VRs:
        return _VRs([self.fmu.variable(n).valueReference for n in names])

    def set_value(self, name: str, value):
        cosim.set_by_type(self.model, self.fmu.variable(name), value)

    def exit_initialization(self):
        self.model.exitInitializationMode()
        self._initialized = True

    def fail(self, what: str, status: int) -> MEError:
        last = next((m[2] for m in reversed(self.messages) if m[0] != "OK"), "")
        return MEError(f"{self.name}: {what} returned {_STATUS.get(status, status)}"
                       + (f": {last}" if last else ""))

    def close(self):
        initialized, instantiated = self._initialized, self._instantiated
        self._initialized = self._instantiated = False
        cosim.release(self.model, initialized, instantiated)


@dataclass
class MEStats:
    mode: str = ""
    method: str = ""
    time_events: int = 0           # events at an announced nextEventTime
    state_events: int = 0          # events located from an event indicator's domain change
    event_iterations: int = 0      # fmi2NewDiscreteStates calls on the controller
    steps: int = 0                 # accepted solver steps
    rhs_evaluations: int = 0       # evaluations of the coupled right-hand side
    indicator_evaluations: int = 0
    restarts: int = 0              # solver (re)starts: the first and one after every event
    # accepted steps at whose end the plant's inputs u1, u2 differed from their values after
    # the last event: 0 when the voltages are piecewise constant (sampled mode, continuous mode
    # with l > 0), about every step when they are not (continuous mode, l = 0)
    u_changes_between_events: int = 0
    wall_time: float = 0.0
    final_time: float = 0.0
    terminated: bool = False       # the FMU asked to terminate (terminateSimulation)
    termination: str = ""          # who and why
    final: dict = field(default_factory=dict)

    def summary(self) -> str:
        s = (f"{self.mode} ({self.method}): t_end = {self.final_time:g} s, "
             f"{self.time_events} time events, {self.state_events} state events, "
             f"{self.steps} steps, "
             f"{self.rhs_evaluations} rhs evaluations, wall time {self.wall_time:.2f} s")
        if self.terminated:
            s += f"\nTERMINATED: {self.termination}"
        return s


def _locate(fun, t_lo, z_lo, t_hi, z_hi, changed, ttol):
    """The earliest instant in (t_lo, t_hi] (to ttol) where an indicator has left the domain
    it had at t_lo, as CVODE's rootfinder does it: a secant on the indicator that crossed
    with the largest fraction, with Illinois-type weighting when the same end is kept twice,
    and a step of at least ttol/2 from either end. `fun(t) -> z`; `changed(z) -> bool array`.
    Returns (t, z) at the end of the final bracket *past* the crossing."""
    alpha, side, side_prev = 1.0, 0, -1
    while t_hi - t_lo > ttol:
        if side == side_prev:
            alpha = alpha * 2.0 if side == 2 else alpha * 0.5
        else:
            alpha = 1.0
        ch = changed(z_hi)
        frac = np.where(ch, np.abs(z_hi) / np.maximum(np.abs(z_hi - z_lo), 1e-300), -1.0)
        i = int(np.argmax(frac))
        denom = z_hi[i] - alpha * z_lo[i]
        t = t_hi - (t_hi - t_lo) * z_hi[i] / denom if denom != 0 else 0.5 * (t_lo + t_hi)
        width = t_hi - t_lo
        sub = 0.1 if width / ttol > 5 else 0.5 / (width / ttol)
        if not t - t_lo >= 0.5 * ttol:
            t = t_lo + sub * width
        if not t_hi - t >= 0.5 * ttol:
            t = t_hi - sub * width
        z = fun(t)
        side_prev = side
        if changed(z).any():
            t_hi, z_hi, side = t, z, 1
        else:
            t_lo, z_lo, side = t, z, 2
    return t_hi, z_hi


class ClosedLoopME:
    """Plant and controller coupled as one Model Exchange system (see the module docstring)."""

    def __init__(self, plant_fmu, ctrl_fmu, ctrl_start: Mapping, plant_start: Mapping | None,
                 start_time: float = 0.0, stop_time: float | None = None,
                 echo_log: bool = False):
        self.plant = self.ctrl = None
        self.plant = MEModel(plant_fmu, plant_start, "plant", start_time, stop_time,
                             echo_log=echo_log)
        self.ctrl = MEModel(ctrl_fmu, ctrl_start, "controller", start_time, stop_time,
                            echo_log=echo_log)
        p, c = self.plant, self.ctrl
        self.models = (p, c)
        self.np_, self.nc = p.nx, c.nx
        self.nx = p.nx + c.nx
        self.nz = p.nz + c.nz
        self.x = _Buffer(self.nx)
        self.dx = _Buffer(self.nx)
        self.z = _Buffer(self.nz)
        self.nominal = _Buffer(self.nx)
        self.x_c_addr = self.x.addr + 8 * p.nx
        self.dx_c_addr = self.dx.addr + 8 * p.nx
        self.z_c_addr = self.z.addr + 8 * p.nz
        self.nom_c_addr = self.nominal.addr + 8 * p.nx
        # the connections: plant outputs x -> controller inputs; controller u -> plant inputs
        self.y_out, self.y_in = p.vrs(STATES), c.vrs(STATES)
        self.u_out, self.u_in = c.vrs(VOLTAGES), p.vrs(VOLTAGES)
        self.y_buf, self.u_buf = _Buffer(len(STATES)), _Buffer(len(VOLTAGES))
        self.u_held = np.zeros(len(VOLTAGES))       # u after the last event
        self._cur_t = None          # (t, y object) last set on the FMUs by the rhs
        self._cur_y = None
        self.stats = MEStats()

    # --- evaluation of the coupled system --------------------------------------------------
    def _set(self, t, y) -> int:
        """Time and states on both, then x -> controller, u -> plant. Returns or-ed statuses."""
        p, c = self.plant, self.ctrl
        self.x.np[:] = y
        s = p.set_time(p.c, t) | c.set_time(c.c, t)
        s |= p.set_states(p.c, self.x.addr, self.np_) | c.set_states(c.c, self.x_c_addr, self.nc)
        s |= p.get_real(p.c, self.y_out.addr, self.y_out.n, self.y_buf.addr)
        s |= c.set_real(c.c, self.y_in.addr, self.y_in.n, self.y_buf.addr)
        s |= c.get_real(c.c, self.u_out.addr, self.u_out.n, self.u_buf.addr)
        s |= p.set_real(p.c, self.u_in.addr, self.u_in.n, self.u_buf.addr)
        self._cur_t, self._cur_y = t, y
        return s

    def rhs(self, t, y):
        p, c = self.plant, self.ctrl
        s = self._set(t, y)
        s |= p.get_derivatives(p.c, self.dx.addr, self.np_)
        s |= c.get_derivatives(c.c, self.dx_c_addr, self.nc)
        self.stats.rhs_evaluations += 1
        if s > 1:                   # or-ed statuses: anything but OK and Warning
            self._diagnose(t, y, "evaluating the derivatives")
        return self.dx.np.copy()

    def indicators(self, t, y) -> np.ndarray:
        p, c = self.plant, self.ctrl
        s = 0
        if not (t == self._cur_t and y is self._cur_y):
            s = self._set(t, y)
        if p.nz:
            s |= p.get_indicators(p.c, self.z.addr, p.nz)
        if c.nz:
            s |= c.get_indicators(c.c, self.z_c_addr, c.nz)
        self.stats.indicator_evaluations += 1
        if s > 1:
            self._diagnose(t, y, "evaluating the event indicators")
        return self.z.np.copy()

    def _diagnose(self, t, y, what):
        """Some call of an evaluation did not return fmi2OK: redo it call by call to name it."""
        p, c = self.plant, self.ctrl
        self.x.np[:] = y
        calls = [
            (p, "fmi2SetTime", lambda: p.set_time(p.c, t)),
            (c, "fmi2SetTime", lambda: c.set_time(c.c, t)),
            (p, "fmi2SetContinuousStates", lambda: p.set_states(p.c, self.x.addr, self.np_)),
            (c, "fmi2SetContinuousStates", lambda: c.set_states(c.c, self.x_c_addr, self.nc)),
            (p, "fmi2GetReal(outputs)", lambda: p.get_real(p.c, self.y_out.addr, self.y_out.n,
                                                           self.y_buf.addr)),
            (c, "fmi2SetReal(inputs)", lambda: c.set_real(c.c, self.y_in.addr, self.y_in.n,
                                                          self.y_buf.addr)),
            (c, "fmi2GetReal(u)", lambda: c.get_real(c.c, self.u_out.addr, self.u_out.n,
                                                     self.u_buf.addr)),
            (p, "fmi2SetReal(u)", lambda: p.set_real(p.c, self.u_in.addr, self.u_in.n,
                                                     self.u_buf.addr)),
            (p, "fmi2GetDerivatives", lambda: p.get_derivatives(p.c, self.dx.addr, self.np_)),
            (c, "fmi2GetDerivatives", lambda: c.get_derivatives(c.c, self.dx_c_addr, self.nc)),
        ]
        for m, name, call in calls:
            st = call()
            if st > 1:
                raise m.fail(f"{name} at t = {t!r} ({what})", st)
        raise MEError(f"a call failed while {what} at t = {t!r}, but not when repeated")

    def _check(self, model: MEModel, what: str, status: int):
        if status > 1:              # fmi2OK and fmi2Warning go on
            raise model.fail(what, status)

    def read_states(self):
        p, c = self.plant, self.ctrl
        self._check(p, "fmi2GetContinuousStates", p.get_states(p.c, self.x.addr, self.np_))
        self._check(c, "fmi2GetContinuousStates", c.get_states(c.c, self.x_c_addr, self.nc))
        self._cur_t = self._cur_y = None
        return self.x.np.copy()

    def read_nominals(self):
        p, c = self.plant, self.ctrl
        self._check(p, "fmi2GetNominals", p.get_nominals(p.c, self.nominal.addr, self.np_))
        self._check(c, "fmi2GetNominals", c.get_nominals(c.c, self.nom_c_addr, self.nc))
        return self.nominal.np.copy()

    # --- events --------------------------------------------------------------------------
    def event_iteration(self, t: float, max_iterations: int = 100):
        """fmi2NewDiscreteStates on both, with the exchanged values propagated, until no one
        needs another iteration and nothing exchanged changed. Returns (states_changed,
        nominals_changed, next_event_time or None, termination message or None)."""
        p, c = self.plant, self.ctrl
        states_changed = nominals_changed = False
        t = float(t)
        for _ in range(max_iterations):
            # x -> controller first, then the controller's event update, then u -> plant
            self._check(p, "fmi2GetReal(outputs)",
                        p.get_real(p.c, self.y_out.addr, self.y_out.n, self.y_buf.addr))
            self._check(c, "fmi2SetReal(inputs)",
                        c.set_real(c.c, self.y_in.addr, self.y_in.n, self.y_buf.addr))
            needed = False
            next_times = []
            for m in (c, p):
                if m is p:
                    self._check(c, "fmi2GetReal(u)",
                                c.get_real(c.c, self.u_out.addr, self.u_out.n, self.u_buf.addr))
                    self._check(p, "fmi2SetReal(u)",
                                p.set_real(p.c, self.u_in.addr, self.u_in.n, self.u_buf.addr))
                st = m.new_discrete_states(m.c, m.event_info_addr)
                if m is c:
                    self.stats.event_iterations += 1
                info = m.event_info
                if st == DISCARD or (st <= 1 and info.terminateSimulation):
                    last = next((x[2] for x in reversed(m.messages) if x[0] != "OK"), "")
                    return (states_changed, nominals_changed, None,
                            f"{m.name}: fmi2NewDiscreteStates(t = {t!r}) returned "
                            f"{_STATUS.get(st, st)} with terminateSimulation = "
                            f"{bool(info.terminateSimulation)}" + (f": {last}" if last else ""))
                if st > 1:
                    raise m.fail(f"fmi2NewDiscreteStates(t = {t!r})", st)
                needed |= bool(info.newDiscreteStatesNeeded)
                states_changed |= bool(info.valuesOfContinuousStatesChanged)
                nominals_changed |= bool(info.nominalsOfContinuousStatesChanged)
                if info.nextEventTimeDefined:
                    next_times.append(info.nextEventTime)
            # did an exchanged value change during this iteration?
            y_before = self.y_buf.np.copy()
            self._check(p, "fmi2GetReal(outputs)",
                        p.get_real(p.c, self.y_out.addr, self.y_out.n, self.y_buf.addr))
            u_before = self.u_buf.np.copy()
            self._check(c, "fmi2GetReal(u)",
                        c.get_real(c.c, self.u_out.addr, self.u_out.n, self.u_buf.addr))
            if not needed and np.array_equal(y_before, self.y_buf.np) \
                    and np.array_equal(u_before, self.u_buf.np):
                self.u_held[:] = self.u_buf.np
                return (states_changed, nominals_changed,
                        min(next_times) if next_times else None, None)
        raise MEError(f"the event iteration at t = {t!r} did not converge in "
                      f"{max_iterations} iterations")

    def enter_event_mode(self):
        for m in self.models:
            self._check(m, "fmi2EnterEventMode", m.enter_event_mode(m.c))

    def enter_continuous_mode(self):
        for m in self.models:
            self._check(m, "fmi2EnterContinuousTimeMode", m.enter_continuous_mode(m.c))

    def completed_integrator_step(self) -> tuple[bool, bool]:
        enter = ctypes.c_int(0)
        term = ctypes.c_int(0)
        step_event = terminate = False
        for m in self.models:
            if m.needs_completed_step:
                self._check(m, "fmi2CompletedIntegratorStep",
                            m.completed_step(m.c, 1, ctypes.addressof(enter),
                                             ctypes.addressof(term)))
                step_event |= bool(enter.value)
                terminate |= bool(term.value)
        return step_event, terminate

    def close(self):
        for m in (self.ctrl, self.plant):
            if m is not None:
                m.close()


def run_closed_loop_me(plant_fmu, ctrl_fmu, stop_time: float = 50.0,
                       l: Sequence[float] = (0.0, 0.0), sample_period: float | None = 1e-3,
                       hysteresis: float | None = None, max_event_rate: float | None = None,
                       params: Mapping | None = None, plant_params: Mapping | None = None,
                       rtol: float = 1e-10, atol_scale: float | None = None,
                       method: str = "auto",
                       max_step: float | None = None,
                       outputs: Iterable[str] = DEFAULT_OUTPUTS,
                       output_interval: float | None = 1e-3, record_events: bool = False,
                       progress: Callable[[float], None] | None = None,
                       echo_log: bool = False) -> tuple[np.ndarray, MEStats]:
    """Simulate plant + controller from t = 0 to stop_time in Model Exchange.

    l              quantization intervals (l1, l2) of eq. (8)
    sample_period  the controller's sample_period: > 0 sampled mode (time events), 0 continuous
                   mode (state events); None leaves the FMU's default
    hysteresis, max_event_rate   the controller's quantizer_hysteresis and max_event_rate
                   (None: FMU defaults)
    params, plant_params         further start values (applied last)
    method         "RK45", "DOP853" (scipy's explicit Runge-Kutta pairs) or "auto": RK45 when
                   time events or max_step bound the steps to 10 ms or less, DOP853 otherwise
    rtol           relative tolerance; absolute tolerance = rtol * atol_scale * nominal of
                   each state (fmi2GetNominalsOfContinuousStates); atol_scale defaults to 1
    max_step       largest solver step. Indicators are checked at the ends of the steps, so an
                   excursion through zero and back within one step goes unnoticed; None: 1 ms
                   in continuous mode with quantization (the loop then slides along cell
                   boundaries with switches about every 1-6 ms), unbounded otherwise
    output_interval  record on this grid t0 + k * output_interval (dense output inside steps,
                   the values after the event where a grid point is an event) and at the
                   stop time; None: no grid
    record_events  also record after every event
    Returns (table, stats): a structured array with 'time' and one field per output (plant
    outputs from the plant, the rest from the controller), and the MEStats. A run that an FMU
    terminates (terminateSimulation / fmi2Discard) returns what was recorded up to then, with
    stats.terminated and stats.termination set.
    """
    wall0 = _time.perf_counter()
    plant_x, ctrl_x = open_fmu(plant_fmu), open_fmu(ctrl_fmu)
    from_plant, from_ctrl = cosim.recording_plan(plant_x, ctrl_x, outputs)
    ctrl_start = {"l1": float(l[0]), "l2": float(l[1])}
    if sample_period is not None:
        ctrl_start["sample_period"] = float(sample_period)
    if hysteresis is not None:
        ctrl_start["quantizer_hysteresis"] = float(hysteresis)
    if max_event_rate is not None:
        ctrl_start["max_event_rate"] = float(max_event_rate)
    ctrl_start.update(params or {})
    t0, t_end = 0.0, float(stop_time)
    eps_t = 1e-12 * max(1.0, abs(t_end))       # times closer than this are the same instant

    rows: list[np.ndarray] = []
    loop = None
    try:
        loop = ClosedLoopME(plant_x, ctrl_x, ctrl_start, plant_params, t0, t_end, echo_log)
        stats = loop.stats
        p, c = loop.plant, loop.ctrl
        mode = ctrl_start.get("sample_period", ctrl_x.start("sample_period"))
        stats.mode = "sampled" if mode and mode > 0 else "continuous"
        if max_step is None:
            quantized = any(ctrl_start.get(k, ctrl_x.start(k)) for k in ("l1", "l2"))
            max_step = CONTINUOUS_MAX_STEP if stats.mode == "continuous" and quantized \
                else math.inf
        if method == "auto":
            bound = min(max_step, mode if stats.mode == "sampled" else math.inf)
            method = "RK45" if bound <= AUTO_RK45_BELOW else "DOP853"
        stats.method = method
        method = METHODS[method]
        rec_p, rec_c = p.vrs(from_plant), c.vrs(from_ctrl)
        rec_pb, rec_cb = _Buffer(rec_p.n), _Buffer(rec_c.n)
        ncol = 1 + rec_p.n + rec_c.n

        def record(t):
            s = 0
            if rec_p.n:
                s |= p.get_real(p.c, rec_p.addr, rec_p.n, rec_pb.addr)
            if rec_c.n:
                s |= c.get_real(c.c, rec_c.addr, rec_c.n, rec_cb.addr)
            if s > 1:
                raise MEError(f"fmi2GetReal of the recorded variables failed at t = {t!r}")
            row = np.empty(ncol)
            row[0] = t
            row[1:1 + rec_p.n] = rec_pb.np
            row[1 + rec_p.n:] = rec_cb.np
            rows.append(row)

        def record_at(t, y):
            """Record at an instant inside a step (continuous time mode, dense output)."""
            s = loop._set(t, y)
            if s > 1:
                loop._diagnose(t, y, "recording")
            record(t)
            loop._cur_t = loop._cur_y = None

        # --- initialization (FMI 2.0, 3.2.3): start values were set, now exit and iterate --
        # inputs of the controller from the plant's initial outputs before leaving
        # initialization, then the event iteration of the initial event mode.
        st = p.get_real(p.c, loop.y_out.addr, loop.y_out.n, loop.y_buf.addr)
        loop._check(p, "fmi2GetReal(outputs)", st)
        loop._check(c, "fmi2SetReal(inputs)",
                    c.set_real(c.c, loop.y_in.addr, loop.y_in.n, loop.y_buf.addr))
        loop._check(c, "fmi2GetReal(u)",
                    c.get_real(c.c, loop.u_out.addr, loop.u_out.n, loop.u_buf.addr))
        loop._check(p, "fmi2SetReal(u)",
                    p.set_real(p.c, loop.u_in.addr, loop.u_in.n, loop.u_buf.addr))
        for m in (p, c):
            m.exit_initialization()
        _, _, next_event, term = loop.event_iteration(t0)
        if term:
            stats.terminated, stats.termination = True, term
            return _finish(rows, from_plant, from_ctrl, stats, loop, wall0, t0,
                           loop.read_states())
        loop.enter_continuous_mode()
        y = loop.read_states()
        nominal = loop.read_nominals()
        atol = rtol * (1.0 if atol_scale is None else atol_scale) * np.abs(nominal)
        t = t0

        grid_k = 0
        def grid_time(k):
            return t0 + k * output_interval
        if output_interval is not None:
            record(t)                       # post-initialization values at t0
            grid_k = 1
        elif record_events:
            record(t)

        z = loop.indicators(t, y) if loop.nz else None
        h_next = None
        tick = max(t_end / 100.0, 1e-300)
        next_tick = t0 + tick

        def positive(zz):
            return zz > 0.0

        def on_grid(tt):
            return output_interval is not None and abs(grid_time(grid_k) - tt) <= eps_t

        def event(tt, yy):
            """An event at tt with the states yy: FMI 2.0 event mode on both and the event
            iteration. Returns (states after the event, next event time, termination)."""
            nonlocal atol, z, grid_k
            if loop._set(tt, yy) > 1:
                loop._diagnose(tt, yy, "entering the event")
            loop.enter_event_mode()
            states_changed, nominals_changed, nxt, why = loop.event_iteration(tt)
            if why:
                return yy, None, why
            loop.enter_continuous_mode()
            if states_changed:
                yy = loop.read_states()
            if nominals_changed:
                atol = rtol * (1.0 if atol_scale is None else atol_scale) * \
                    np.abs(loop.read_nominals())
            loop._cur_t = loop._cur_y = None
            if loop.nz:
                z = loop.indicators(tt, yy)
            # the FMUs hold (tt, yy) and the values after the event: record those, as a CS
            # master records after setting the inputs at a communication point
            if on_grid(tt):
                record(tt)
                grid_k += 1
            elif record_events:
                record(tt)
            return yy, nxt, None

        while t < t_end - eps_t:
            # integrate to the earliest of: the next time event, the stop time
            t_bound, is_time_event = t_end, False
            if next_event is not None and next_event < t_end + eps_t:
                if next_event <= t - eps_t:
                    raise MEError(f"nextEventTime {next_event!r} is before t = {t!r}")
                t_bound, is_time_event = min(next_event, t_end), True
            state_event = False
            if t_bound - t <= eps_t:
                t = t_bound          # a state event a hair before the time event: no step
            else:
                first = None if h_next is None else min(h_next, t_bound - t)
                solver = method(loop.rhs, t, y, t_bound, rtol=rtol, atol=atol,
                                max_step=max_step, first_step=first)
                stats.restarts += 1
                z_dom = positive(z) if z is not None else None
                while solver.status == "running":
                    msg = solver.step()
                    if solver.status == "failed":
                        raise MEError(f"{method.__name__} failed at t = {solver.t!r}: {msg}")
                    stats.steps += 1
                    t_old, t_new = solver.t_old, solver.t
                    dense = t_hit = None
                    if loop.nz:
                        z_new = loop.indicators(t_new, solver.y)
                        if (positive(z_new) != z_dom).any():
                            dense = solver.dense_output()

                            def z_at(tt):
                                return loop.indicators(tt, dense(tt))
                            t_hit, z_hit = _locate(z_at, t_old, z, t_new, z_new,
                                                   lambda zz: positive(zz) != z_dom,
                                                   1e-12 * max(1.0, abs(t_new)))
                        z = z_new
                    # grid points inside (t_old, min(t_new, t_hit)): on the dense output
                    if output_interval is not None:
                        t_rec = t_new if t_hit is None else t_hit
                        while grid_time(grid_k) < t_rec - eps_t:
                            tg = grid_time(grid_k)
                            if dense is None:
                                dense = solver.dense_output()
                            record_at(tg, dense(tg))
                            grid_k += 1
                    if t_hit is not None:
                        t, z = t_hit, z_hit
                        y = dense(t_hit) if t_hit != t_new else solver.y.copy()
                        state_event = True
                        break
                    step_event, terminate = loop.completed_integrator_step()
                    if terminate:
                        stats.terminated = True
                        stats.termination = "fmi2CompletedIntegratorStep: terminateSimulation"
                        t, y = t_new, solver.y.copy()
                        break
                    if step_event:        # a step event is handled like a state event
                        t, y, state_event = t_new, solver.y.copy(), True
                        break
                    # u1, u2 as the plant last got them, inside (t_old, t_new]: at t_new
                    # (these pairs end a step with a rhs there) or at a grid point
                    if not np.array_equal(loop.u_buf.np, loop.u_held):
                        stats.u_changes_between_events += 1
                    if progress is not None and t_new >= next_tick:
                        progress((t_new - t0) / (t_end - t0))
                        next_tick = t_new + tick
                if stats.terminated:
                    break
                h_next = solver.h_abs if solver.h_abs > 0 else h_next
                if not state_event:
                    t, y = solver.t, solver.y.copy()
            if state_event:
                stats.state_events += 1
            elif is_time_event and abs(t - next_event) <= eps_t:
                stats.time_events += 1
            else:                         # the stop time, no event there
                break
            was_time_event = not state_event
            y, next_event, term = event(t, y)
            if term:
                stats.terminated, stats.termination = True, term
                break
            if was_time_event and next_event is not None and next_event <= t + eps_t:
                raise MEError(f"after the time event at t = {t!r} the next event time "
                              f"{next_event!r} is not later (FMI 2.0: nextEventTime > time)")
        # the stop time is always recorded (like cosim.run_closed_loop's last point)
        if not stats.terminated and (output_interval is not None or record_events) \
                and (not rows or rows[-1][0] < t - eps_t):
            record_at(t, y)
        stats.final_time = t
        return _finish(rows, from_plant, from_ctrl, stats, loop, wall0, t, y)
    finally:
        if loop is not None:
            loop.close()
        if progress is not None:
            progress(1.0)


def _finish(rows, from_plant, from_ctrl, stats, loop, wall0, t, y):
    """The recording as a table; the final time and the master's state vector y there."""
    stats.final_time = t
    names = loop.plant.state_names + loop.ctrl.state_names
    stats.final = dict(zip(names, map(float, y)))
    stats.wall_time = _time.perf_counter() - wall0
    cols = ["time"] + from_plant + from_ctrl
    data = np.array(rows) if rows else np.empty((0, len(cols)))
    return cosim._table(cols, data), stats


def _write_csv(path: str, result: np.ndarray):
    names = result.dtype.names
    data = np.column_stack([result[n] for n in names]) if len(result) else \
        np.empty((0, len(names)))
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.12g")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Model Exchange closed loop of the 2-DOF "
                                             "helicopter (plant + quantized adaptive controller)")
    ap.add_argument("--mode", choices=("sampled", "continuous"), default="sampled")
    ap.add_argument("--l", type=float, default=0.0, help="quantization interval l1 = l2 [V]")
    ap.add_argument("--stop-time", type=float, default=50.0)
    ap.add_argument("--sample-period", type=float, default=1e-3,
                    help="sampled mode: the controller's sample period [s]")
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--method", choices=("auto", "RK45", "DOP853"), default="auto")
    ap.add_argument("--hysteresis", type=float, default=None,
                    help="continuous mode: quantizer_hysteresis [V] (FMU default 0.01)")
    ap.add_argument("--max-event-rate", type=float, default=None,
                    help="the controller's max_event_rate [1/s] (FMU default 1e5)")
    ap.add_argument("--max-step", type=float, default=None,
                    help="largest solver step [s] (default: 1 ms in continuous mode with l > 0)")
    ap.add_argument("--output-interval", type=float, default=1e-3)
    ap.add_argument("--record-events", action="store_true")
    ap.add_argument("--out", default=None, help="write the time series to this CSV file")
    ap.add_argument("--fmu-dir", default=os.path.join("target", "fmu"))
    ap.add_argument("--log", action="store_true", help="echo the FMUs' messages")
    a = ap.parse_args(argv)
    r, stats = run_closed_loop_me(
        os.path.join(a.fmu_dir, cosim.PLANT_FILE), os.path.join(a.fmu_dir, cosim.CONTROLLER_FILE),
        stop_time=a.stop_time, l=(a.l, a.l),
        sample_period=a.sample_period if a.mode == "sampled" else 0.0,
        hysteresis=a.hysteresis, max_event_rate=a.max_event_rate, rtol=a.rtol, method=a.method,
        max_step=a.max_step, output_interval=a.output_interval, record_events=a.record_events,
        echo_log=a.log)
    print(stats.summary())
    f = stats.final
    if f:
        print(f"final: z_track = {f['z_track']:.9g} rad^2 s, u_total = {f['u_total']:.9g} V^2 s, "
              f"pitch = {f['pitch']:.9g} rad, yaw = {f['yaw']:.9g} rad")
    if a.out:
        _write_csv(a.out, r)
        print(f"wrote {a.out} ({len(r)} rows)")
    return 2 if stats.terminated else 0


if __name__ == "__main__":
    sys.exit(main())
