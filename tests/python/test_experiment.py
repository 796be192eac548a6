"""The main job, end to end, with a short stop time."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import paper
import reference_loop
from conftest import REPO
from experiment import run

LEVELS = ["0", "0.1", "0.5", "1", "1.5"]
STOP = 5.0


def close_to_printed(cell: str, value: float) -> bool:
    """`cell` is `value` rounded to the digits it shows (half a unit of its last digit, plus
    1e-9 relative for two loops that differ by rounding)."""
    text = cell.strip().lstrip("+")
    mantissa = text.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    half_unit = 0.5 * 10.0 ** (exponent - decimals)
    return abs(float(text) - value) <= half_unit + 1e-9 * abs(value)


def parse_table(path):
    """The markdown table of table_I.md as a list of {header: cell} dicts."""
    lines = [ln for ln in open(path, encoding="utf-8") if ln.startswith("|")]
    header = [c.strip() for c in lines[0].strip().strip("|").split("|")]
    assert set(lines[1].replace("|", "").strip()) <= {"-"}
    return [dict(zip(header, (c.strip() for c in ln.strip().strip("|").split("|"))))
            for ln in lines[2:]]


def test_main_job_writes_everything(fmu_dir, tmp_path):
    out = tmp_path / "results"
    proc = subprocess.run([sys.executable, os.path.join(REPO, "experiment", "run.py"),
                           "--stop-time", f"{STOP:g}", "--out", str(out), "--fmu-dir", fmu_dir],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    # the sweep's progress bar (tqdm) and a line per finished run
    assert "sweep: 100%" in proc.stderr and "5/5 runs done]" in proc.stderr, proc.stderr
    assert all(f"l={level}: 100% at " in proc.stderr for level in LEVELS), proc.stderr
    assert str(out / "table_I.md") in proc.stdout           # says where it wrote

    for level in LEVELS:
        csv = out / run.csv_name(float(level))
        data = np.genfromtxt(csv, delimiter=",", names=True)
        assert set(run.OUTPUTS) <= set(data.dtype.names)
        assert len(data) == 501 and data["time"][-1] == STOP    # every 10 ms, to t_end
    for png in ("fig5_l0_response.png", "fig6_l0_znorm.png",
                "fig7_l1_response.png", "fig8_l1_znorm_mu.png"):
        with open(out / png, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n", png
        assert (out / png).stat().st_size > 20_000, png

    rows = parse_table(out / "table_I.md")
    assert [r["l"] for r in rows] == LEVELS
    late_from = 5.0                                           # the table's "t >= 5 s"
    for r in rows:
        level = float(r["l"])
        ref = reference_loop.simulate(reference_loop.Scenario(l=(level, level)), t_end=STOP,
                                      record_every=10)         # the CSVs' 10 ms grid
        z_track, u_total = ref["z_track"], ref["u_total"]
        z_late = max(row[10] for row in ref["rows"] if row[0] >= late_from - 1e-9)
        paper_z, paper_u = paper.TABLE_I[level]
        # each cell is the independent loop's value to the digits printed
        assert close_to_printed(r["z_track sim"], z_track), (level, r["z_track sim"], z_track)
        assert close_to_printed(r["u_total sim"], u_total), (level, r["u_total sim"], u_total)
        assert close_to_printed(r["u_total rel. diff"].rstrip(" %"),
                                100 * (u_total - paper_u) / paper_u), (level, r)
        assert close_to_printed(r[f"max ‖z‖ for t ≥ {late_from:g} s"], z_late), (level, r)
        assert close_to_printed(r["μ (eq. 45)"], paper.mu(level)), (level, r)
        assert float(r["z_track paper (hardware)"]) == paper_z
        assert float(r["u_total paper (hardware)"]) == paper_u
        # and so is the end of the CSV (written with 10 digits)
        data = np.genfromtxt(out / run.csv_name(level), delimiter=",", names=True)
        assert data["z_track"][-1] == pytest.approx(z_track, rel=1e-8)
        assert data["u_total"][-1] == pytest.approx(u_total, rel=1e-8)


def test_main_job_through_fmi3_equals_fmi2(fmu_dir, tmp_path):
    """The same models through FMI 3.0: the main job's 50 s sweep gives the same Table I, every
    CSV byte and every figure byte as through FMI 2.0; and the loop itself is bit-identical at
    every communication point (compared at full precision, not through the CSV's 10 digits)."""
    fmi3_dir = os.path.join(fmu_dir, "fmi3")
    import fmpy
    from experiment import coupling
    for name in (coupling.PLANT_FILE, coupling.CONTROLLER_FILE):
        assert fmpy.read_model_description(os.path.join(fmi3_dir, name)).fmiVersion == "3.0"
    outs = {}
    for version, directory in (("2", fmu_dir), ("3", fmi3_dir)):
        out = tmp_path / f"fmi{version}"
        proc = subprocess.run([sys.executable, os.path.join(REPO, "experiment", "run.py"),
                               "--fmi", version, "--out", str(out), "--fmu-dir", directory],
                              cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        assert f"FMI {version}.0" in proc.stderr
        outs[version] = out
    names = sorted(os.listdir(outs["2"]))
    assert names == sorted(os.listdir(outs["3"]))
    assert "table_I.md" in names and any(n.endswith(".png") for n in names)
    for name in names:
        a, b = (outs[v] / name for v in ("2", "3"))
        assert a.read_bytes() == b.read_bytes(), name

    plant = {v: os.path.join(d, coupling.PLANT_FILE) for v, d in (("2", fmu_dir), ("3", fmi3_dir))}
    ctrl = {v: os.path.join(d, coupling.CONTROLLER_FILE) for v, d in (("2", fmu_dir), ("3", fmi3_dir))}
    runs = {v: coupling.run_cosim(plant[v], ctrl[v], stop_time=50.0, outputs=run.OUTPUTS,
                                  ctrl_start={"l1": 1.0, "l2": 1.0}) for v in ("2", "3")}
    assert runs["2"].dtype.names == runs["3"].dtype.names and len(runs["2"]) == 50001
    for name in runs["2"].dtype.names:
        assert runs["2"][name].tobytes() == runs["3"][name].tobytes(), name
