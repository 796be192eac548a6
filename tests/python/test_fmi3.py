"""The FMI 3.0 FMUs (target/fmu/fmi3) through fmpy's own FMI 3.0 simulation, against the same
models through FMI 2.0: the plant in Model Exchange with CVode (the FMI 2.0 run is
test_model_exchange's), and the closed loop's Co-Simulation (test_experiment has the main job)."""
from __future__ import annotations

import os

import fmpy
import numpy as np
import pytest

from experiment import cosim, coupling
from test_model_exchange import PLANT_STOP, SCHEDULE, input_table


def fmi3(fmu_dir: str, name: str) -> str:
    return os.path.join(fmu_dir, "fmi3", name)


def test_a_refused_call_names_the_fmi3_function(fmu_dir):
    """The masters' wrapper makes FMI 2.0's calls on the fmi3 functions; a refusal names the
    function the FMU was called through, as the FMU's own message does."""
    with coupling.slave(fmi3(fmu_dir, cosim.PLANT_FILE)) as s:
        s.step(0.0, 0.01)
        refused = r"fmi3DoStep\(t=0\.5, h=0\.01\) returned Error"
        with pytest.raises(coupling.FMUError, match=refused):
            s.step(0.5, 0.01)           # not the instance's time: the FMU must refuse
        assert (s.fn("GetReal"), s.fn("NewDiscreteStates")) == ("fmi3GetFloat64",
                                                                "fmi3UpdateDiscreteStates")


def test_plant_model_exchange_fmi3_equals_fmi2(fmu_dir, plant_fmu):
    """fmpy's CVode (rtol 1e-10) on the plant's FMI 3.0 Model Exchange interface follows the
    FMI 2.0 one to 1e-9 rad: the same equations behind fmi3GetContinuousStateDerivatives."""
    table = input_table(SCHEDULE, PLANT_STOP)
    # set_stop_time=False: fmpy's CVode steps past the stop time (test_model_exchange)
    kwargs = dict(fmi_type="ModelExchange", relative_tolerance=1e-10, stop_time=PLANT_STOP,
                  output_interval=1e-3, input=table, output=list(cosim.STATES),
                  set_stop_time=False)
    me2 = fmpy.simulate_fmu(plant_fmu, **kwargs)
    me3 = fmpy.simulate_fmu(fmi3(fmu_dir, cosim.PLANT_FILE), **kwargs)
    assert fmpy.read_model_description(fmi3(fmu_dir, cosim.PLANT_FILE)).fmiVersion == "3.0"
    assert np.array_equal(me2["time"], me3["time"])
    worst = max(np.abs(me2[s] - me3[s]).max() for s in cosim.STATES)
    print(f"\n[FMI 3] plant ME through fmpy CVode: largest |FMI 3 - FMI 2| = {worst:.2e}")
    assert worst <= 1e-9
    assert np.abs(me3["yaw"]).max() > 0.1                     # the run is not trivial


def _me_pair(fmu_dir, plant_fmu, ctrl_fmu, **kwargs):
    from experiment import me_master
    outputs = list(cosim.STATES) + ["u1", "u2", "z_track", "u_total", "theta1_hat_1",
                                    "beta2_hat_2"]
    runs = {}
    for version, (p, c) in (("2", (plant_fmu, ctrl_fmu)),
                            ("3", (fmi3(fmu_dir, cosim.PLANT_FILE),
                                   fmi3(fmu_dir, cosim.CONTROLLER_FILE)))):
        runs[version] = me_master.run_closed_loop_me(p, c, outputs=outputs, **kwargs)
    return runs, outputs


def test_clocked_controller_in_model_exchange_equals_the_fmi2_sampled_mode(fmu_dir, plant_fmu,
                                                                            ctrl_fmu):
    """The paper's 50 s loop, l = 1, Model Exchange with the controller sampled every 1 ms:
    through FMI 2.0 by the FMU's time events, through FMI 3.0 by its clock, whose ticks
    experiment/me_master.py schedules from fmi3GetIntervalDecimal and activates in Event Mode.
    q(u) bit for bit, the states to 1e-12."""
    runs, outputs = _me_pair(fmu_dir, plant_fmu, ctrl_fmu, stop_time=50.0, l=(1.0, 1.0),
                             sample_period=1e-3)
    (r2, s2), (r3, s3) = runs["2"], runs["3"]
    print(f"\n[FMI 3] ME clocked: {s3.summary()}\n[FMI 2] ME sampled: {s2.summary()}")
    assert s3.time_events == s2.time_events == 50_000 and not s3.terminated
    assert np.array_equal(r2["time"], r3["time"])
    for name in ("u1", "u2"):
        assert r2[name].tobytes() == r3[name].tobytes(), name
    worst = max(np.abs(r2[n] - r3[n]).max() for n in outputs if n not in ("u1", "u2"))
    print(f"[FMI 3] largest |FMI 3 - FMI 2| of the states and metrics: {worst:.2e}")
    assert worst <= 1e-12


def test_continuous_mode_through_fmi3_equals_fmi2(fmu_dir, plant_fmu, ctrl_fmu):
    """sample_period = 0: the clock does not tick (fmi3GetIntervalDecimal says so), and the
    quantizer's state events give the FMI 2.0 run's values."""
    runs, outputs = _me_pair(fmu_dir, plant_fmu, ctrl_fmu, stop_time=5.0, l=(1.0, 1.0),
                             sample_period=0.0)
    (r2, s2), (r3, s3) = runs["2"], runs["3"]
    assert s3.time_events == 0 and s3.state_events == s2.state_events > 0
    for name in outputs:
        assert r2[name].tobytes() == r3[name].tobytes(), name
