"""An importer that knows nothing of FMI 3.0 clocks, for the tests: fmpy's own algorithms
(fmpy 0.3.32, fmpy.simulation.simulateME and its ForwardEuler / fmpy.sundials.CVodeSolver)
driving several Model Exchange FMUs coupled in a loop, or fmpy's FMU3Slave in Co-Simulation
with event mode. It never calls fmi3SetClock and never asks for a clock's interval: the sampled
models must announce their samples as time events (nextEventTime), as an FMI 2.0 importer
expects. The same master runs the FMI 2.0 FMUs, so that the two versions are compared on the
same arithmetic.

Model Exchange: the parts' continuous states are stacked into one vector; every evaluation
sets time and states on all parts, then passes the connections in their order (each a get on
one part and a set on another), then reads derivatives or event indicators. The loop is
simulateME's: the next communication point is the next output point, cut at the earliest
nextEventTime; after each solver step fmiSetTime and fmiCompletedIntegratorStep; at a time,
state or step event, Event Mode on every part, the event iteration part by part in the loop's
order (connections passed before each), Continuous-Time Mode, solver reset. Like fmpy, the
stop time is passed to the FMUs (stopTimeDefined) unless set_stop_time is False, which CVode
needs: it steps past the stop time (tests/python/test_model_exchange.py)."""
from __future__ import annotations

import ctypes
from ctypes import c_double, c_int, c_uint
from dataclasses import dataclass
from math import isclose
from typing import Mapping, Sequence

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.simulation import ForwardEuler
from fmpy.sundials import CVodeSolver


def _address(p) -> int:
    """The address a solver's double pointer points to."""
    return ctypes.addressof(p.contents)


def _raw(dll_path: str, fmi3: bool, me: bool):
    """The functions a step calls, from a second handle on the FMU's library, with addresses
    for pointers: fmpy's wrappers (argument conversion, a status check per call) would cost
    the 50 s loops several minutes under CVode. Statuses are checked by the caller."""
    lib = ctypes.CDLL(dll_path)
    v, p, n, d = ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, c_double
    prefix = "fmi3" if fmi3 else "fmi2"
    names = {"get": ("GetFloat64" if fmi3 else "GetReal", [v, p, n, p] + ([n] if fmi3 else [])),
             "set": ("SetFloat64" if fmi3 else "SetReal", [v, p, n, p] + ([n] if fmi3 else []))}
    if me:
        names.update({
            "set_time": ("SetTime", [v, d]),
            "get_x": ("GetContinuousStates", [v, p, n]),
            "set_x": ("SetContinuousStates", [v, p, n]),
            "get_dx": ("GetContinuousStateDerivatives" if fmi3 else "GetDerivatives", [v, p, n]),
            "get_z": ("GetEventIndicators", [v, p, n]),
            "get_nominals": ("GetNominalsOfContinuousStates", [v, p, n])})
    out = {}
    for key, (name, argtypes) in names.items():
        f = getattr(lib, prefix + name)
        f.argtypes, f.restype = argtypes, c_int
        out[key] = f
    return lib, out


def _check(status: int, what: str):
    if status > 1:
        raise RuntimeError(f"{what} returned status {status}")


ME, CS, CS_EVENT_MODE = "me", "cs", "cs-event-mode"


class Part:
    """One FMU of the loop through fmpy's classes, instantiated for Model Exchange (ME),
    Co-Simulation (CS) or FMI 3.0 Co-Simulation with eventModeUsed (CS_EVENT_MODE)."""

    def __init__(self, path: str, start: Mapping[str, float], name: str, interface: str = ME):
        md = read_model_description(path)
        self.md = md
        self.fmi3 = md.fmiVersion == "3.0"
        self.cs = interface != ME
        kind = md.coSimulation if self.cs else md.modelExchange
        cls = {(ME, False): FMU2Model, (ME, True): FMU3Model, (CS, False): FMU2Slave,
               (CS_EVENT_MODE, True): FMU3Slave}[interface, self.fmi3]
        self.fmu = cls(guid=md.guid, unzipDirectory=extract(path),
                       modelIdentifier=kind.modelIdentifier, instanceName=name)
        if interface == CS_EVENT_MODE:
            self.fmu.instantiate(eventModeUsed=True)
        else:
            self.fmu.instantiate()
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.start = dict(start)
        self.nx = md.numberOfContinuousStates if not self.cs else 0
        self.nz = md.numberOfEventIndicators if not self.cs else 0
        self._lib, self.raw = _raw(self.fmu.dll._name, self.fmi3, not self.cs)
        c = self.fmu.component
        self.c = c if isinstance(c, int) else ctypes.cast(c, ctypes.c_void_p).value
        get, set_ = self.raw["get"], self.raw["set"]
        if self.fmi3:
            self.get_reals = lambda vrs, n, buf: _check(get(self.c, vrs, n, buf, n), "fmi3GetFloat64")
            self.set_reals = lambda vrs, n, buf: _check(set_(self.c, vrs, n, buf, n), "fmi3SetFloat64")
        else:
            self.get_reals = lambda vrs, n, buf: _check(get(self.c, vrs, n, buf), "fmi2GetReal")
            self.set_reals = lambda vrs, n, buf: _check(set_(self.c, vrs, n, buf), "fmi2SetReal")

    def get(self, names: Sequence[str]) -> list[float]:
        return (self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal)([self.vr[n] for n in names])

    def enter_initialization(self, start_time: float, stop_time: float | None):
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        else:
            self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self.fmu.enterInitializationMode()
        setter = self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal
        for name, value in self.start.items():
            setter([self.vr[name]], [value])

    def update(self):
        """One event iteration: (discrete states need update, terminate, next event time)."""
        r = self.fmu.updateDiscreteStates() if self.fmi3 else self.fmu.newDiscreteStates()
        need, terminate, _, _, defined, next_time = r
        return need, terminate, (next_time if defined else None)


@dataclass
class Connection:
    """src.out[i] → dst.in[i], one get and one set of preallocated arrays (their addresses)."""
    src: Part
    dst: Part
    n: int
    vr_src: object
    vr_dst: object
    buf: object

    @staticmethod
    def of(src: Part, outputs: Sequence[str], dst: Part, inputs: Sequence[str]) -> "Connection":
        n = len(outputs)
        arrays = [(c_uint * n)(*[src.vr[o] for o in outputs]),
                  (c_uint * n)(*[dst.vr[i] for i in inputs]), (c_double * n)()]
        c = Connection(src, dst, n, *(ctypes.addressof(a) for a in arrays))
        c._keep = arrays
        return c

    def transfer(self):
        self.src.get_reals(self.vr_src, self.n, self.buf)
        self.dst.set_reals(self.vr_dst, self.n, self.buf)


class Loop:
    """Parts in the order the loop is evaluated, and their connections in that order."""

    def __init__(self, parts: Sequence[Part], connections: Sequence[Connection]):
        self.parts = list(parts)
        self.connections = list(connections)
        self.into = {id(p): [c for c in self.connections if c.dst is p] for p in self.parts}
        self.nx = sum(p.nx for p in self.parts)
        self.nz = sum(p.nz for p in self.parts)

    def propagate(self):
        for c in self.connections:
            c.transfer()

    def initialize(self, start_time: float, stop_time: float | None):
        """Initialization Mode on every part with its start values, the connections passed,
        then Initialization Mode left, part by part in the loop's order."""
        for p in self.parts:
            p.enter_initialization(start_time, stop_time)
        self.propagate()
        for p in self.parts:
            p.fmu.exitInitializationMode()

    def finish(self):
        for p in self.parts:
            p.fmu.terminate()
            p.fmu.freeInstance()

    def _each(self, p, fn: str, indicators=False):
        """fn of every part on its slice of the stacked vector behind p."""
        address = _address(p)
        for part in self.parts:
            n = part.nz if indicators else part.nx
            if n:
                _check(part.raw[fn](part.c, address, n), fn)
                address += 8 * n

    # the solver's callbacks (fmpy's signatures: a pointer and a length)
    def set_time(self, t):
        for p in self.parts:
            _check(p.raw["set_time"](p.c, t), "fmiSetTime")

    def get_x(self, px, nx):
        self._each(px, "get_x")

    def set_x(self, px, nx):
        self._each(px, "set_x")

    def get_dx(self, pdx, nx):
        self.propagate()
        self._each(pdx, "get_dx")

    def get_z(self, pz, nz):
        self.propagate()
        self._each(pz, "get_z", indicators=True)

    def get_nominals(self, p, nx):
        self._each(p, "get_nominals")

    def event_iteration(self):
        """Every part's event update, in the loop's order, with its inputs passed first,
        until none needs another; the earliest next event time."""
        next_times: dict[int, float | None] = {}
        need_any = True
        while need_any:
            need_any = False
            for p in self.parts:
                for c in self.into[id(p)]:
                    c.transfer()
                need, terminate, next_time = p.update()
                if terminate:
                    raise RuntimeError(f"{p.fmu.instanceName} asked to terminate")
                need_any |= need
                next_times[id(p)] = next_time
        self.propagate()
        times = [t for t in next_times.values() if t is not None]
        return min(times) if times else None


class _NoInput:
    """fmpy's Input, for a loop without external inputs."""

    def apply(self, *args, **kwargs):
        pass

    def nextEvent(self, t):
        return float("inf")


def simulate_me(loop: Loop, solver: str, stop_time: float, output_interval: float,
                record: Sequence[tuple[Part, Sequence[str]]], step_size: float | None = None,
                relative_tolerance: float = 1e-6, start_time: float = 0.0,
                set_stop_time: bool = True):
    """fmpy's simulateME over the loop; the recorded values at every output point, with a
    count of the time events."""
    loop.initialize(start_time, stop_time if set_stop_time else None)
    next_event_time = loop.event_iteration()
    for p in loop.parts:
        p.fmu.enterContinuousTimeMode()

    args = dict(nx=loop.nx, nz=loop.nz, get_x=loop.get_x, set_x=loop.set_x, get_dx=loop.get_dx,
                get_z=loop.get_z, input=_NoInput())
    if solver == "Euler":
        solver_ = ForwardEuler(**args)
        interval = step_size or output_interval
    else:
        solver_ = CVodeSolver(get_nominals=loop.get_nominals, set_time=loop.set_time,
                              startTime=start_time, maxStep=(stop_time - start_time) / 50.0,
                              relativeTolerance=relative_tolerance, **args)
        interval = output_interval

    rows, time_events = [], 0

    def sample(t):
        rows.append(_row(t, record))

    time, n_steps = start_time, 0
    next_regular = time
    while True:
        if isclose(time, next_regular):
            sample(time)
        if time > stop_time or isclose(time, stop_time):
            break
        next_regular = start_time + (n_steps + 1) * interval
        t_next = next_regular
        if next_event_time is not None and t_next > next_event_time and not isclose(t_next, next_event_time):
            t_next = next_event_time
        if t_next > stop_time and not isclose(t_next, stop_time):
            t_next = stop_time
        time_event = next_event_time is not None and isclose(t_next, next_event_time)
        state_event, _, time = solver_.step(time, t_next)
        loop.set_time(time)
        if isclose(time, next_regular):
            n_steps += 1
        step_event = False
        for p in loop.parts:
            enter, terminate = p.fmu.completedIntegratorStep()
            if terminate:
                raise RuntimeError(f"{p.fmu.instanceName} asked to terminate")
            step_event |= bool(enter)
        if time_event or state_event or step_event:
            time_events += bool(time_event)
            for p in loop.parts:
                p.fmu.enterEventMode()
            next_event_time = loop.event_iteration()
            for p in loop.parts:
                p.fmu.enterContinuousTimeMode()
            solver_.reset(time)
    loop.finish()
    return np.array(rows), time_events


def _row(t: float, record: Sequence[tuple[Part, Sequence[str]]]) -> list[float]:
    return [t] + [x for part, names in record for x in part.get(names)]


def simulate_cs_plain(parts: Sequence[Part], connections: Sequence[Connection],
                      stop_time: float, step: float, record: Sequence[tuple[Part, Sequence[str]]]):
    """FMI 2.0 Co-Simulation, the reference of the event-mode loop: at every communication point
    the connections in their order, then every part's doStep."""
    loop = Loop(parts, connections)
    loop.initialize(0.0, stop_time)
    rows = []
    n = round(stop_time / step)
    for k in range(n + 1):
        t = k * step
        loop.propagate()
        rows.append(_row(t, record))
        if k == n:
            break
        for p in parts:
            p.fmu.doStep(t, step)
    loop.finish()
    return np.array(rows)


def simulate_cs_event_mode(parts: Sequence[Part], connections: Sequence[Connection],
                           stop_time: float, step: float,
                           record: Sequence[tuple[Part, Sequence[str]]]):
    """FMI 3.0 Co-Simulation with event mode, clock-unaware: fixed communication steps; a part
    whose step asks for event handling goes to Event Mode, updates its discrete states (no
    fmi3SetClock) and returns to Step Mode; the connections are passed at every communication
    point in their order, each part's inputs before its event update."""
    loop = Loop(parts, connections)
    loop.initialize(0.0, stop_time)
    loop.event_iteration()
    for p in parts:
        p.fmu.enterStepMode()
    rows, events = [], 0
    n = round(stop_time / step)
    for k in range(n + 1):
        t = k * step
        rows.append(_row(t, record))
        if k == n:
            break
        pending = []
        for p in parts:
            need_event, terminate, early, last = p.fmu.doStep(t, step)
            if terminate or early:
                raise RuntimeError(f"{p.fmu.instanceName}: terminate {terminate}, early {early}")
            if need_event:
                pending.append(p)
        for p in pending:
            p.fmu.enterEventMode()
        events += bool(pending)
        for p in parts:
            for c in loop.into[id(p)]:
                c.transfer()
            if p in pending:
                need, terminate, _ = p.update()
                if need or terminate:
                    raise RuntimeError(f"{p.fmu.instanceName}: need {need}, terminate {terminate}")
        loop.propagate()
        for p in pending:
            p.fmu.enterStepMode()
    loop.finish()
    return np.array(rows), events
