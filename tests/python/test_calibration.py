"""experiment/calibrate.py: the fit reproduces the l = 0 hardware row it was fitted
to; the predictions for the other rows are plain runs with the same plant (nothing refitted),
checked here against full-precision CSV runs recomputed independently; μ0 is the calibrated
l = 0 run's max ||z|| after the transient.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from conftest import REPO
from experiment import calibrate
from experiment.study import RUNNER
from experiment.study_rerun import csv_run


@pytest.fixture(scope="module")
def result(tmp_path_factory, fmu_dir):
    out = tmp_path_factory.mktemp("calibration")
    subprocess.run([sys.executable, "-m", "experiment.calibrate", "--out", str(out), "--fmu-dir", fmu_dir],
                   cwd=REPO, check=True, capture_output=True, text=True)
    with open(out / "calibration.json") as f:
        return out, json.load(f)


def csv_metrics(tmp_path, fmu_dir, l, params):
    _, r = csv_run(RUNNER, fmu_dir, l, params, str(tmp_path))
    late = r["time"] >= calibrate.TRANSIENT
    return float(r["z_track"][-1]), float(r["u_total"][-1]), float(r["z_norm"][late].max())


def test_the_fitted_row_is_reproduced(result):
    _, c = result
    for key in ("z_track", "u_total"):
        assert c["predicted"][key][0] == pytest.approx(calibrate.MEASURED[key][0], rel=1e-4)
    # Both effects are really on: friction and a thrust-gain change.
    assert c["coulomb_friction"] > 0.0 and c["thrust_gain_scale"] != 1.0


def test_predictions_are_runs_of_the_calibrated_plant(result, tmp_path, fmu_dir):
    out, c = result
    assert c["levels"] == [0.0, 0.1, 0.5, 1.0, 1.5]
    for i, l in ((0, 0.0), (3, 1.0)):
        d = tmp_path / f"l{l}"
        d.mkdir()
        z_track, u_total, z_max = csv_metrics(d, fmu_dir, l, c["params"])
        assert c["predicted"]["z_track"][i] == z_track
        assert c["predicted"]["u_total"][i] == u_total
        if i == 0:
            assert c["mu0"] == z_max
    for name in ("calibration.md", "table.png", "fig9_analogue.png"):
        assert os.path.getsize(out / name) > 0
    # The ideal rows are the main job's Table I (unchanged by the effects being available).
    assert c["ideal"]["z_track"][3] == pytest.approx(2.01041e-4, rel=1e-5)
