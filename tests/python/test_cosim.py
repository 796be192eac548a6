"""The master itself: status checking, name lookup, recording grid, cleanup."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from experiment import cosim, coupling


def test_error_status_raises(plant_fmu):
    with coupling.slave(plant_fmu) as s:
        s.step(0.0, 0.01)
        with pytest.raises(coupling.FMUError, match="fmi2DoStep.*Error"):
            s.step(0.5, 0.01)           # not the instance's time: the FMU must refuse


def test_unknown_name_is_reported(plant_fmu, ctrl_fmu):
    with pytest.raises(KeyError, match="nosuch"):
        coupling.slave(plant_fmu, {"nosuch": 1.0})
    with pytest.raises(KeyError, match="z_nrom"):
        cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=0.01, outputs=("z_nrom",))


def test_failed_initialization_releases_the_instance(plant_fmu):
    with pytest.raises(FMICallException):
        coupling.slave(plant_fmu, {"m": -1.0})
    with coupling.slave(plant_fmu) as s:          # the library is usable again
        assert s.get_values(["m"])["m"] > 0


def test_recording_grid_ends_at_stop_time(plant_fmu, ctrl_fmu):
    r = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=0.105, step=1e-3, record_every=10,
                              outputs=("pitch", "u1", "z_track"))
    assert np.allclose(r["time"], np.append(np.arange(0, 0.101, 0.01), 0.105), atol=1e-12)
    assert r.dtype.names == ("time", "pitch", "u1", "z_track")
    with pytest.raises(ValueError):
        cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=0.1005, step=1e-3)


def test_sweep_in_workers_equals_sequential(plant_fmu, ctrl_fmu):
    kw = dict(stop_time=1.0, outputs=("pitch", "yaw", "z_track"))
    seen = []
    par = cosim.run_sweep(plant_fmu, ctrl_fmu, [0.0, 1.0], workers=2,
                          progress=lambda l, f: seen.append((l, f)), **kw)
    seq = cosim.run_sweep(plant_fmu, ctrl_fmu, [0.0, 1.0], workers=1, **kw)
    assert list(par) == [0.0, 1.0]
    for l in par:
        assert np.array_equal(par[l], seq[l])
    assert {(l, 1.0) for l in (0.0, 1.0)} <= set(seen)
