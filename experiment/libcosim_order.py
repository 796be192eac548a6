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
fmi2DoStep is h_k = t_k+1 - t_k (not a constant h), both reproduced, so that the FMUs see
bit-identical arguments. The loop is experiment/coupling.py's run_cosim in its LIBCOSIM_ORDER.
"""
from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np

from experiment import coupling

DEFAULT_OUTPUTS = ("pitch", "yaw", "pitch_rate", "yaw_rate",
                   "u1", "u2", "z_track", "u_total", "z_norm")

# The controller's parameter set bound in HelicopterLoop.ssp (build/src/ssp.rs).
SSP_CONTROLLER_PARAMETERS = {"c1": 6.0, "c2": 6.0, "c3": 3.0, "c4": 3.0,
                             "l1": 1.0, "l2": 1.0, "u10": 0.0, "u20": 0.0}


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
    return coupling.run_cosim(plant_fmu, ctrl_fmu, coupling.LIBCOSIM_ORDER, stop_time, step,
                              SSP_CONTROLLER_PARAMETERS if params is None else params,
                              plant_params, outputs, record_every)
