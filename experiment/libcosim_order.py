"""An fmpy master that calls the two FMUs exactly as libcosim's fixed-step algorithm does.

libcosim (0.11.2, the one in libcosimpy 0.0.6) runs the SSP loop
target/fmu/HelicopterLoop.ssp differently from the main job (experiment/cosim.py). Every unit
keeps a cache of the values to set and of the outputs last read; the algorithm steps all units
first and transfers outputs -> inputs only afterwards. The sequence below was read from
libcosim's sources (fixed_step_algorithm.cpp, slave_simulator.cpp, ssp_loader.cpp) and checked
call by call with a tracing FMI shim put in place of the FMUs' binaries (every fmi2 call with its
arguments logged while libcosimpy ran the SSP):

    instantiate both units
    controller: fmi2SetReal(SSP parameter set)          initial values, in the instantiated state
    setup:      fmi2SetupExperiment(start 0, no tolerance, no stop time),
                fmi2EnterInitializationMode, get outputs
    2 iterations (one per unit):
                set what is pending (iteration 1: the controller's SSP parameters once more,
                nothing for the plant), get outputs, transfer
    start:      set what is pending, fmi2ExitInitializationMode, get outputs, transfer
    step k:     set what is pending, fmi2DoStep(t_k, h_k), get outputs, transfer

"get outputs" reads the connected outputs: x = (pitch, yaw, pitch_rate, yaw_rate) of the plant,
q(u) = (u1, u2) of the controller; "transfer" copies them into the other unit's pending inputs,
applied at its next "set". So in step k the controller gets x(t_k) and integrates with its own
q(u(t_k)) (direct feedthrough), but the plant is driven over [t_k, t_k+1] by the u1, u2 the
controller put out after its step k-1, i.e. computed from x(t_k-1) with the estimates and the
reference at t_k: a one-step delay on the state feedback that the main job (set x(t_k), read
q(u(t_k)), step) does not have. Step 0 uses the u read after fmi2ExitInitializationMode, which
already belongs to x(0).

libcosim's clock counts integer nanoseconds: t_k = (k * h_ns) / 1e9 and the step handed to
fmi2DoStep is h_k = t_k+1 - t_k (not a constant h), both reproduced here, so that the FMUs see
bit-identical arguments.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np
from fmpy.fmi2 import FMU2Slave, fmi2OK, fmi2True, fmi2ValueReference

from experiment import cosim
from experiment.cosim import FMUError, STATES, VOLTAGES, buffer, open_fmu

DEFAULT_OUTPUTS = ("pitch", "yaw", "pitch_rate", "yaw_rate",
                   "u1", "u2", "z_track", "u_total", "z_norm")

# The controller's parameter set bound in HelicopterLoop.ssp (build/src/ssp.rs).
SSP_CONTROLLER_PARAMETERS = {"c1": 6.0, "c2": 6.0, "c3": 3.0, "c4": 3.0,
                             "l1": 1.0, "l2": 1.0, "u10": 0.0, "u20": 0.0}


class _Unit:
    """One FMU instance driven phase by phase (cosim.Slave initializes in one go)."""

    def __init__(self, fmu, instance_name: str):
        self.fmu = open_fmu(fmu)
        md = self.fmu.model_description
        self.name = instance_name
        self._instantiated = self._initialized = False
        self._s = FMU2Slave(guid=md.guid, unzipDirectory=self.fmu.unzipdir,
                            modelIdentifier=md.coSimulation.modelIdentifier,
                            instanceName=instance_name)
        try:
            self._s.instantiate(loggingOn=False)
        except BaseException:
            self._s.freeLibrary()
            raise
        self._instantiated = True
        dll = self._s.dll
        self._c = self._s.component
        self._get_real, self._set_real, self._do_step = dll.fmi2GetReal, dll.fmi2SetReal, dll.fmi2DoStep

    def vrs(self, names: Sequence[str]):
        for n in names:
            if self.fmu.variable(n).type != "Real":
                raise TypeError(f"{self.name}: {n} is not a Real")
        refs = [self.fmu.variable(n).valueReference for n in names]
        return (fmi2ValueReference * len(refs))(*refs)

    def _check(self, what: str, status: int):
        if status != fmi2OK:
            raise FMUError(f"{self.name}: {what} returned {cosim._STATUS.get(status, status)}")

    def get(self, vr, n, buf):
        self._check("fmi2GetReal", self._get_real(self._c, vr, n, buf))

    def set(self, vr, n, buf):
        self._check("fmi2SetReal", self._set_real(self._c, vr, n, buf))

    def step(self, t: float, h: float):
        self._check(f"fmi2DoStep(t={t!r}, h={h!r})", self._do_step(self._c, t, h, fmi2True))

    def setup(self):
        self._s.setupExperiment(tolerance=None, startTime=0.0, stopTime=None)
        self._s.enterInitializationMode()
        self._initialized = True

    def exit_initialization(self):
        self._s.exitInitializationMode()

    def close(self):
        initialized, instantiated = self._initialized, self._instantiated
        self._initialized = self._instantiated = False
        cosim.release(self._s, initialized, instantiated)


def _real_parameters(unit: _Unit, params: Mapping):
    names = list(params)
    vr = unit.vrs(names)
    buf, val = buffer(max(1, len(names)))
    val[:len(names)] = [float(params[n]) for n in names]
    return vr, len(names), buf


def run_libcosim_order(plant_fmu, ctrl_fmu, stop_time: float = 10.0, step: float = 1e-3,
                       params: Mapping | None = None, plant_params: Mapping | None = None,
                       outputs: Iterable[str] = DEFAULT_OUTPUTS,
                       record_every: int = 1) -> np.ndarray:
    """Co-simulate plant and controller in libcosim's fixed-step order up to stop_time.

    params        controller parameters (Real), set like libcosim sets an SSP parameter set;
                  None = the set bound in HelicopterLoop.ssp (SSP_CONTROLLER_PARAMETERS)
    plant_params  plant parameters (Real), same treatment; None = the FMU's defaults
    outputs       names to record: plant outputs from the plant, everything else from the
                  controller; the values are those libcosim's observers see: read after
                  fmi2ExitInitializationMode (row t = 0) and after each fmi2DoStep
    record_every  every n-th communication point (and always the last)
    Returns a structured array with 'time' (libcosim's t_k) and one field per output; the last
    row holds the values at stop_time.
    """
    step_ns = int(round(step * 1e9))
    if step_ns <= 0 or not math.isclose(step_ns, step * 1e9, rel_tol=0, abs_tol=1e-6):
        raise ValueError(f"step {step} is not a whole number of nanoseconds")
    n = int(round(stop_time * 1e9)) // step_ns
    if n < 1 or n * step_ns != int(round(stop_time * 1e9)):
        raise ValueError(f"stop_time {stop_time} is not a positive multiple of step {step}")
    ctrl_params = dict(SSP_CONTROLLER_PARAMETERS if params is None else params)
    plant_params = dict(plant_params or {})

    outputs = list(outputs)
    plant_fmu, ctrl_fmu = open_fmu(plant_fmu), open_fmu(ctrl_fmu)
    plant_outputs = set(plant_fmu.names("output"))
    from_plant = [o for o in outputs if o in plant_outputs]
    from_ctrl = [o for o in outputs if o not in plant_outputs]
    # What each unit reads after every phase: the connected outputs, then what is recorded.
    plant_read = list(STATES) + [o for o in from_plant if o not in STATES]
    ctrl_read = list(VOLTAGES) + [o for o in from_ctrl if o not in VOLTAGES]

    ks = cosim._recorded_steps(n, record_every)
    data = np.empty((len(ks), 1 + len(outputs)))
    pick_plant = [plant_read.index(o) for o in from_plant]
    pick_ctrl = [ctrl_read.index(o) for o in from_ctrl]
    col_plant = slice(1, 1 + len(from_plant))
    col_ctrl = slice(1 + len(from_plant), data.shape[1])

    plant = ctrl = None
    try:
        plant = _Unit(plant_fmu, "plant")
        ctrl = _Unit(ctrl_fmu, "controller")
        p_vr, p_n, p_pbuf = _real_parameters(plant, plant_params)
        c_vr, c_n, c_pbuf = _real_parameters(ctrl, ctrl_params)
        p_read_vr, c_read_vr = plant.vrs(plant_read), ctrl.vrs(ctrl_read)
        x_in, u_in = ctrl.vrs(STATES), plant.vrs(VOLTAGES)
        p_buf, p_val = buffer(len(plant_read))         # the units' output caches
        c_buf, c_val = buffer(len(ctrl_read))
        x_pend, x_pend_val = buffer(len(STATES))       # pending inputs (libcosim's set caches)
        u_pend, u_pend_val = buffer(len(VOLTAGES))
        n_p, n_c = len(plant_read), len(ctrl_read)
        pending = False                                # nothing transferred yet

        def transfer():
            x_pend_val[:] = p_val[:4]
            u_pend_val[:] = c_val[:2]

        def set_pending(first_iteration: bool = False):
            if first_iteration:                        # only the initial values are pending
                if c_n:
                    ctrl.set(c_vr, c_n, c_pbuf)
                if p_n:
                    plant.set(p_vr, p_n, p_pbuf)
            elif pending:
                ctrl.set(x_in, 4, x_pend)
                plant.set(u_in, 2, u_pend)

        def get_outputs():
            ctrl.get(c_read_vr, n_c, c_buf)
            plant.get(p_read_vr, n_p, p_buf)

        # initial values (the SSP parameter sets), in the instantiated state
        if c_n:
            ctrl.set(c_vr, c_n, c_pbuf)
        if p_n:
            plant.set(p_vr, p_n, p_pbuf)
        # setup
        ctrl.setup()
        plant.setup()
        get_outputs()
        # one iteration per unit to propagate initial values
        for i in range(2):
            set_pending(first_iteration=(i == 0))
            get_outputs()
            transfer()
            pending = True
        # start
        set_pending()
        ctrl.exit_initialization()
        plant.exit_initialization()
        get_outputs()
        transfer()

        i_rec = 0

        def record(t: float):
            nonlocal i_rec
            data[i_rec, 0] = t
            data[i_rec, col_plant] = p_val[pick_plant]
            data[i_rec, col_ctrl] = c_val[pick_ctrl]
            i_rec += 1

        if ks[0] == 0:
            record(0.0)
        next_rec = ks[i_rec] if i_rec < len(ks) else -1
        t = 0.0
        for k in range(n):
            t_next = ((k + 1) * step_ns) / 1e9             # libcosim's to_double_time_point
            set_pending()
            h = t_next - t                                 # libcosim's to_double_duration
            ctrl.step(t, h)
            plant.step(t, h)
            get_outputs()
            transfer()
            t = t_next
            if k + 1 == next_rec:
                record(t)
                next_rec = ks[i_rec] if i_rec < len(ks) else -1
    finally:
        for u in (ctrl, plant):
            if u is not None:
                u.close()
    return cosim._table(["time"] + from_plant + from_ctrl, data)
