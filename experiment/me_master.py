"""A Model Exchange master for the paper's closed loop: plant + controller, one ODE.

Both FMUs are instantiated as Model Exchange models (fmpy's low-level FMU2Model, or FMU3Model
for the FMI 3.0 FMUs: experiment/coupling.py's Instance) and their continuous states are
stacked into one vector, [plant (6: eq. 1's four and the two motor lags'), controller (11)],
which a real ODE solver integrates: scipy's explicit Runge-Kutta pairs with error control and
dense output, RK45 (Dormand-Prince 5(4)) where the steps are short anyway, DOP853 (8(5,3))
otherwise. The master, not the solver, owns the events:

* time events: the earliest nextEventTime announced by fmi2NewDiscreteStates (in FMI 3.0
  fmi3UpdateDiscreteStates, which coupling.Instance calls under the same name; the controller's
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
read derivatives / indicators / outputs: the main order of experiment/coupling.py's Exchange,
which, with its Instance wrapper, this master is built on.

Why one-step methods and not CVode (fmpy.sundials.CVodeSolver, BDF): the sampled mode restarts
the integration every sample period (the plant input jumps). A multistep method restarts at
order 1 with a tiny step: at rtol = 1e-10 fmpy's CVode needs 31.5 right-hand sides per 1 ms
sample (1 s of the loop: 0.83 s wall, pitch 5e-8 rad off the CS loop); a one-step method
restarts with the previous step size and covers a sample in one step: RK45 7 right-hand sides
(0.18 s), DOP853 13 (0.23 s), both within 3e-13 rad of the CS loop.

Speed: the right-hand side makes 10 FMI calls (5.6 us in all); they go through coupling's raw
ctypes prototypes (addresses of preallocated buffers, no per-call conversion), and their
statuses are or-ed and checked once; only a failure is repeated call by call to name it. What remains is scipy's per-step
overhead (about 60 us) and its solver construction at every restart (about 20 us).
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import sys
import time as _time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
from scipy.integrate import DOP853, RK45

from experiment import coupling
from experiment.coupling import (DISCARD, MODEL_EXCHANGE, STATUS, VOLTAGES, WARNING, Buffer,
                                 Call, FMUError, Instance, checked, open_fmu, run_calls)
from experiment.cosim import DEFAULT_OUTPUTS

METHODS = {"DOP853": DOP853, "RK45": RK45}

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


class MEError(FMUError):
    """The Model Exchange loop cannot go on (the solver failed, event times do not advance)."""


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
    # accepted steps in which the plant's inputs u1, u2 (as last set, at the step's end or a
    # grid point inside it) differed from their values after the last event: 0 when the
    # voltages are piecewise constant (sampled mode, continuous mode with l > 0), about every
    # step when they are not (continuous mode, l = 0)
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
    """Plant and controller coupled as one Model Exchange system (see the module docstring):
    one state vector [plant, controller], the exchange in the main order, events on both."""

    def __init__(self, plant_fmu, ctrl_fmu, ctrl_start: Mapping, plant_start: Mapping | None,
                 start_time: float = 0.0, stop_time: float | None = None,
                 echo_log: bool = False, from_plant: Sequence[str] = (),
                 from_ctrl: Sequence[str] = ()):
        self.plant = self.ctrl = None
        try:
            self.plant = Instance(plant_fmu, MODEL_EXCHANGE, "plant", echo_log=echo_log)
            self.plant.initialize(plant_start, start_time, stop_time, exit=False)
            self.ctrl = Instance(ctrl_fmu, MODEL_EXCHANGE, "controller", echo_log=echo_log)
            self.ctrl.initialize(ctrl_start, start_time, stop_time, exit=False)
        except BaseException:
            self.close()
            raise
        p, c = self.plant, self.ctrl
        self.models = (p, c)
        self.np_, self.nc = p.nx, c.nx
        self.nx, self.nz = p.nx + c.nx, p.nz + c.nz
        self.x, self.dx = Buffer(self.nx), Buffer(self.nx)
        self.z, self.nominal = Buffer(self.nz), Buffer(self.nx)
        self.x_c_addr = self.x.addr + 8 * p.nx          # the controller's part of each vector
        self.nom_c_addr = self.nominal.addr + 8 * p.nx
        self.exchange = coupling.Exchange(p, c, from_plant, from_ctrl)
        self.u_held = np.zeros(len(VOLTAGES))           # u after the last event
        self._set_calls = [
            Call(p, p.fn("SetContinuousStates"), p.set_states, p.c, self.x, p.nx),
            Call(c, c.fn("SetContinuousStates"), c.set_states, c.c, self.x_c_addr, c.nx),
        ] + self.exchange.main
        self._derivative_calls = [
            Call(p, p.fn("GetDerivatives"), p.get_derivatives, p.c, self.dx, p.nx),
            Call(c, c.fn("GetDerivatives"), c.get_derivatives, c.c, self.dx.addr + 8 * p.nx,
                 c.nx),
        ]
        self._indicator_calls = [
            Call(m, m.fn("GetEventIndicators"), m.get_indicators, m.c, addr, m.nz)
            for m, addr in ((p, self.z.addr), (c, self.z.addr + 8 * p.nz)) if m.nz]
        self._cur_t = None          # (t, y object) last set on the FMUs by an evaluation
        self._cur_y = None
        self.stats = MEStats()

    # --- evaluation of the coupled system --------------------------------------------------
    def _set(self, t, y) -> int:
        """Time and states on both, then x -> controller, u -> plant. Returns or-ed statuses."""
        p, c = self.plant, self.ctrl
        self.x.np[:] = y
        s = p.set_time(p.c, t) | c.set_time(c.c, t) | run_calls(self._set_calls)
        self._cur_t, self._cur_y = t, y
        return s

    def forget(self):
        """The FMUs no longer hold what an evaluation set (an event, a recording between)."""
        self._cur_t = self._cur_y = None

    def set_checked(self, t, y, what: str):
        if self._set(t, y) > WARNING:
            self._diagnose(t, y, what)

    def rhs(self, t, y):
        s = self._set(t, y) | run_calls(self._derivative_calls)
        self.stats.rhs_evaluations += 1
        if s > WARNING:
            self._diagnose(t, y, "evaluating the derivatives", self._derivative_calls)
        return self.dx.np.copy()

    def indicators(self, t, y) -> np.ndarray:
        s = 0
        if not (t == self._cur_t and y is self._cur_y):
            s = self._set(t, y)
        s |= run_calls(self._indicator_calls)
        self.stats.indicator_evaluations += 1
        if s > WARNING:
            self._diagnose(t, y, "evaluating the event indicators", self._indicator_calls)
        return self.z.np.copy()

    def _diagnose(self, t, y, what: str, then: Sequence[Call] = ()):
        """Some call of an evaluation did not return OK: redo it call by call to name it."""
        self.x.np[:] = y
        context = f" at t = {t!r} ({what})"
        for m in self.models:
            m.check(m.set_time(m.c, t), m.fn("SetTime") + context)
        checked(self._set_calls + list(then), context)
        raise MEError(f"a call failed while {what} at t = {t!r}, but not when repeated")

    def read_states(self):
        p, c = self.plant, self.ctrl
        p.check(p.get_states(p.c, self.x.addr, self.np_), p.fn("GetContinuousStates"))
        c.check(c.get_states(c.c, self.x_c_addr, self.nc), c.fn("GetContinuousStates"))
        self.forget()
        return self.x.np.copy()

    def read_nominals(self):
        p, c = self.plant, self.ctrl
        p.check(p.get_nominals(p.c, self.nominal.addr, self.np_),
                p.fn("GetNominalsOfContinuousStates"))
        c.check(c.get_nominals(c.c, self.nom_c_addr, self.nc),
                c.fn("GetNominalsOfContinuousStates"))
        return self.nominal.np.copy()

    # --- events --------------------------------------------------------------------------
    def event_iteration(self, t: float, max_iterations: int = 100):
        """fmi2NewDiscreteStates (fmi3UpdateDiscreteStates) on both, with the exchanged values
        propagated, until no one needs another iteration and nothing exchanged changed.
        Returns (states_changed, nominals_changed, next_event_time or None, termination message
        or None)."""
        p, c, ex = self.plant, self.ctrl, self.exchange
        states_changed = nominals_changed = False
        t = float(t)
        for m in self.models:               # FMI 3.0: a tick of an input clock, once per event
            m.tick_clocks(t, 1e-12 * max(1.0, abs(t)))
        for _ in range(max_iterations):
            # x -> controller first, then the controller's event update, then u -> plant
            checked(ex.to_controller)
            needed = False
            next_times = []
            for m, inputs in ((c, ()), (p, ex.to_plant)):
                checked(inputs)
                st = m.new_discrete_states(m.c, m.event_info_addr)
                if m is c:
                    self.stats.event_iterations += 1
                info = m.event_info
                if st == DISCARD or (st <= WARNING and info.terminateSimulation):
                    last = m.last_message()
                    return (states_changed, nominals_changed, None,
                            f"{m.name}: {m.fn('NewDiscreteStates')}(t = {t!r}) returned "
                            f"{STATUS.get(st, st)} with terminateSimulation = "
                            f"{bool(info.terminateSimulation)}" + (f": {last}" if last else ""))
                m.check(st, f"{m.fn('NewDiscreteStates')}(t = {t!r})")
                needed |= bool(info.newDiscreteStatesNeeded)
                states_changed |= bool(info.valuesOfContinuousStatesChanged)
                nominals_changed |= bool(info.nominalsOfContinuousStatesChanged)
                if info.nextEventTimeDefined:
                    next_times.append(info.nextEventTime)
            # did an exchanged value change during this iteration?
            x_before, u_before = ex.x_values.copy(), ex.u_values.copy()
            checked(ex.read)
            if not needed and np.array_equal(x_before, ex.x_values) \
                    and np.array_equal(u_before, ex.u_values):
                self.u_held[:] = ex.u_values
                return (states_changed, nominals_changed,
                        min(next_times) if next_times else None, None)
        raise MEError(f"the event iteration at t = {t!r} did not converge in "
                      f"{max_iterations} iterations")

    def enter_event_mode(self):
        for m in self.models:
            m.check(m.enter_event_mode(m.c), m.fn("EnterEventMode"))

    def enter_continuous_mode(self):
        for m in self.models:
            m.check(m.enter_continuous_mode(m.c), m.fn("EnterContinuousTimeMode"))

    def completed_integrator_step(self) -> tuple[bool, bool]:
        enter = ctypes.c_int(0)
        term = ctypes.c_int(0)
        step_event = terminate = False
        for m in self.models:
            if m.needs_completed_step:
                m.check(m.completed_step(m.c, 1, ctypes.addressof(enter), ctypes.addressof(term)),
                        m.fn("CompletedIntegratorStep"))
                step_event |= bool(enter.value)
                terminate |= bool(term.value)
        return step_event, terminate

    def close(self):
        for m in (self.ctrl, self.plant):
            if m is not None:
                m.close()


def _positive(z):
    """The domain of each indicator, z > 0 versus z <= 0 (FMI 2.0 section 3.1)."""
    return z > 0.0


class _Run:
    """One run of run_closed_loop_me in named steps: start (leave initialization, the initial
    event), then, until the stop time, integrate (one solver run up to the next time event, a
    state event or the stop time) and event; where the integration is (t, y, the indicators z,
    the next time event) and what is recorded live here."""

    def __init__(self, loop: ClosedLoopME, method, rtol: float, atol_scale: float | None,
                 max_step: float, t0: float, t_end: float, output_interval: float | None,
                 record_events: bool, progress, recorder: coupling.Recorder):
        self.loop, self.stats, self.recorder = loop, loop.stats, recorder
        self.method, self.rtol, self.atol_scale, self.max_step = method, rtol, atol_scale, max_step
        self.t0, self.t_end = t0, t_end
        self.eps_t = 1e-12 * max(1.0, abs(t_end))   # times closer than this are the same instant
        self.output_interval, self.record_events = output_interval, record_events
        self.progress = progress
        self.tick = max(t_end / 100.0, 1e-300)
        self.next_tick = t0 + self.tick
        self.grid_k = 0
        self.t, self.y, self.z = t0, None, None
        self.atol = None
        self.h_next = None
        self.next_event = None

    def _atol(self, nominals):
        return self.rtol * (1.0 if self.atol_scale is None else self.atol_scale) * np.abs(nominals)

    # --- recording -----------------------------------------------------------------------
    def record(self, t):
        """The FMUs hold the values at t: read the recorded ones."""
        checked(self.loop.exchange.read_recording, f" at t = {t!r} (recording)")
        self.recorder.add(t)

    def record_at(self, t, y):
        """Record at an instant inside a step (continuous time mode, dense output)."""
        self.loop.set_checked(t, y, "recording")
        self.record(t)
        self.loop.forget()

    def grid_time(self) -> float:
        return self.t0 + self.grid_k * self.output_interval

    def on_grid(self, t) -> bool:
        return self.output_interval is not None and abs(self.grid_time() - t) <= self.eps_t

    def record_grid(self, solver, until: float, dense):
        """The grid points of the step just taken before `until`, on its dense output (made
        here if not yet). Returns the dense output."""
        while self.grid_time() < until - self.eps_t:
            tg = self.grid_time()
            if dense is None:
                dense = solver.dense_output()
            self.record_at(tg, dense(tg))
            self.grid_k += 1
        return dense

    # --- the steps of a run --------------------------------------------------------------
    def start(self) -> str | None:
        """Leave initialization (FMI 2.0, 3.2.3): the controller's inputs from the plant's
        initial outputs and the plant's u from those, exit, the initial event iteration,
        continuous time mode, the first recording. Returns the termination an FMU asked for."""
        loop = self.loop
        checked(loop.exchange.main)
        for m in loop.models:
            m.exit_initialization()
            m.start_clocks(self.t0)
        _, _, self.next_event, term = loop.event_iteration(self.t0)
        if term:
            self.y = loop.read_states()
            return term
        loop.enter_continuous_mode()
        self.y = loop.read_states()
        self.atol = self._atol(loop.read_nominals())
        if self.output_interval is not None:
            self.record(self.t)             # post-initialization values at t0
            self.grid_k = 1
        elif self.record_events:
            self.record(self.t)
        self.z = loop.indicators(self.t, self.y) if loop.nz else None
        return None

    def integrate(self, t_bound: float) -> bool:
        """Integrate from t towards t_bound. Returns True where it stopped at a state event (or
        a step event); stats.terminated where an FMU asked to terminate."""
        if t_bound - self.t <= self.eps_t:
            self.t = t_bound          # a state event a hair before the time event: no step
            return False
        first = None if self.h_next is None else min(self.h_next, t_bound - self.t)
        solver = self.method(self.loop.rhs, self.t, self.y, t_bound, rtol=self.rtol,
                             atol=self.atol, max_step=self.max_step, first_step=first)
        self.stats.restarts += 1
        z_dom = _positive(self.z) if self.z is not None else None
        stop = None
        while solver.status == "running" and stop is None:
            msg = solver.step()
            if solver.status == "failed":
                raise MEError(f"{self.method.__name__} failed at t = {solver.t!r}: {msg}")
            self.stats.steps += 1
            stop = self._after_step(solver, z_dom)
        if stop == "terminate":
            return False
        self.h_next = solver.h_abs if solver.h_abs > 0 else self.h_next
        if stop is None:
            self.t, self.y = solver.t, solver.y.copy()
        return stop == "event"

    def _after_step(self, solver, z_dom) -> str | None:
        """An accepted step: a located indicator crossing, the grid points inside, the FMUs'
        completed-step call. Returns "event" or "terminate" where the integration stops."""
        loop, stats = self.loop, self.stats
        t_old, t_new = solver.t_old, solver.t
        dense = t_hit = None
        if loop.nz:
            z_new = loop.indicators(t_new, solver.y)
            if (_positive(z_new) != z_dom).any():
                dense = solver.dense_output()
                t_hit, z_hit = _locate(lambda tt: loop.indicators(tt, dense(tt)), t_old, self.z,
                                       t_new, z_new, lambda zz: _positive(zz) != z_dom,
                                       1e-12 * max(1.0, abs(t_new)))
            self.z = z_new
        if self.output_interval is not None:
            dense = self.record_grid(solver, t_new if t_hit is None else t_hit, dense)
        if t_hit is not None:
            self.t, self.z = t_hit, z_hit
            self.y = dense(t_hit) if t_hit != t_new else solver.y.copy()
            return "event"
        step_event, terminate = loop.completed_integrator_step()
        if terminate or step_event:          # a step event is handled like a state event
            self.t, self.y = t_new, solver.y.copy()
            if terminate:
                stats.terminated = True
                stats.termination = (loop.plant.fn("CompletedIntegratorStep")
                                     + ": terminateSimulation")
            return "terminate" if terminate else "event"
        # u1, u2 as the plant last got them, inside (t_old, t_new]: at t_new (these pairs end
        # a step with a rhs there) or at a grid point
        if not np.array_equal(loop.exchange.u_values, loop.u_held):
            stats.u_changes_between_events += 1
        if self.progress is not None and t_new >= self.next_tick:
            self.progress((t_new - self.t0) / (self.t_end - self.t0))
            self.next_tick = t_new + self.tick
        return None

    def event(self, after_time_event: bool) -> str | None:
        """An event at t: event mode on both and the event iteration, back to continuous time
        mode, the values after it recorded where asked. Returns the termination an FMU asked
        for."""
        loop, t = self.loop, self.t
        loop.set_checked(t, self.y, "entering the event")
        loop.enter_event_mode()
        states_changed, nominals_changed, next_event, why = loop.event_iteration(t)
        if why:
            return why
        loop.enter_continuous_mode()
        if states_changed:
            self.y = loop.read_states()
        if nominals_changed:
            self.atol = self._atol(loop.read_nominals())
        loop.forget()
        if loop.nz:
            self.z = loop.indicators(t, self.y)
        # the FMUs hold (t, y) and the values after the event: record those, as a CS master
        # records after setting the inputs at a communication point
        if self.on_grid(t):
            self.record(t)
            self.grid_k += 1
        elif self.record_events:
            self.record(t)
        if after_time_event and next_event is not None and next_event <= t + self.eps_t:
            raise MEError(f"after the time event at t = {t!r} the next event time "
                          f"{next_event!r} is not later (FMI 2.0: nextEventTime > time)")
        self.next_event = next_event
        return None

    def run(self):
        stats = self.stats
        term = self.start()
        while not term and self.t < self.t_end - self.eps_t:
            # integrate to the earliest of: the next time event, the stop time
            t_bound, is_time_event = self.t_end, False
            if self.next_event is not None and self.next_event < self.t_end + self.eps_t:
                if self.next_event <= self.t - self.eps_t:
                    raise MEError(f"nextEventTime {self.next_event!r} is before t = {self.t!r}")
                t_bound, is_time_event = min(self.next_event, self.t_end), True
            state_event = self.integrate(t_bound)
            if stats.terminated:
                return
            if state_event:
                stats.state_events += 1
            elif is_time_event and abs(self.t - self.next_event) <= self.eps_t:
                stats.time_events += 1
            else:                         # the stop time, no event there
                break
            term = self.event(after_time_event=not state_event)
        if term:
            stats.terminated, stats.termination = True, term
            return
        # the stop time is always recorded (like cosim.run_closed_loop's last point)
        last = self.recorder.last_time()
        if (self.output_interval is not None or self.record_events) \
                and (last is None or last < self.t - self.eps_t):
            self.record_at(self.t, self.y)


def _controller_start(l, sample_period, hysteresis, max_event_rate, params) -> dict:
    start = {"l1": float(l[0]), "l2": float(l[1])}
    for name, value in (("sample_period", sample_period), ("quantizer_hysteresis", hysteresis),
                        ("max_event_rate", max_event_rate)):
        if value is not None:
            start[name] = float(value)
    start.update(params or {})
    return start


def _solver_settings(ctrl: coupling.ExtractedFMU, ctrl_start: Mapping, method: str,
                     max_step: float | None) -> tuple[str, str, float]:
    """(mode, method, max_step) with the defaults of run_closed_loop_me filled in."""
    period = ctrl_start.get("sample_period", ctrl.start("sample_period"))
    mode = "sampled" if period and period > 0 else "continuous"
    if max_step is None:
        quantized = any(ctrl_start.get(k, ctrl.start(k)) for k in ("l1", "l2"))
        max_step = CONTINUOUS_MAX_STEP if mode == "continuous" and quantized else math.inf
    if method == "auto":
        bound = min(max_step, period if mode == "sampled" else math.inf)
        method = "RK45" if bound <= AUTO_RK45_BELOW else "DOP853"
    return mode, method, max_step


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
    from_plant, from_ctrl = coupling.recording_plan(plant_x, ctrl_x, outputs)
    ctrl_start = _controller_start(l, sample_period, hysteresis, max_event_rate, params)
    t0, t_end = 0.0, float(stop_time)
    loop = None
    try:
        loop = ClosedLoopME(plant_x, ctrl_x, ctrl_start, plant_params, t0, t_end, echo_log,
                            from_plant, from_ctrl)
        stats = loop.stats
        stats.mode, stats.method, max_step = _solver_settings(ctrl_x, ctrl_start, method,
                                                              max_step)
        rows = 2 + int((t_end - t0) / output_interval) if output_interval else 1024
        recorder = coupling.Recorder(loop.exchange, from_plant, from_ctrl, capacity=rows)
        run = _Run(loop, METHODS[stats.method], rtol, atol_scale, max_step, t0, t_end,
                   output_interval, record_events, progress, recorder)
        run.run()
        stats.final_time = run.t
        stats.final = dict(zip(loop.plant.state_names + loop.ctrl.state_names,
                               map(float, run.y)))
        stats.wall_time = _time.perf_counter() - wall0
        return recorder.table(), stats
    finally:
        if loop is not None:
            loop.close()
        if progress is not None:
            progress(1.0)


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
    ap.add_argument("--fmi", choices=("2", "3"), default="2",
                    help="FMI version: 2 (sampled mode by time events) or 3 (sampled mode by "
                         "the controller's clock, activated here at each tick)")
    ap.add_argument("--fmu-dir", default=None,
                    help="directory with the two .fmu files (target/fmu, or target/fmu/fmi3)")
    ap.add_argument("--log", action="store_true", help="echo the FMUs' messages")
    a = ap.parse_args(argv)
    if a.fmu_dir is None:
        a.fmu_dir = os.path.join("target", "fmu", *(["fmi3"] if a.fmi == "3" else []))
    r, stats = run_closed_loop_me(
        os.path.join(a.fmu_dir, coupling.PLANT_FILE),
        os.path.join(a.fmu_dir, coupling.CONTROLLER_FILE),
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
        coupling.write_csv(a.out, r, digits=12)
        print(f"wrote {a.out} ({len(r)} rows)")
    return 2 if stats.terminated else 0


if __name__ == "__main__":
    sys.exit(main())
