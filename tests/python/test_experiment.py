"""The main job, end to end, with a short stop time."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from conftest import REPO
from experiment import run

LEVELS = ["0", "0.1", "0.5", "1", "1.5"]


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
                           "--stop-time", "5", "--out", str(out), "--fmu-dir", fmu_dir],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "l=1.5: 100%" in proc.stderr                     # per-run progress
    assert str(out / "table_I.md") in proc.stdout           # says where it wrote

    for level in LEVELS:
        csv = out / run.csv_name(float(level))
        data = np.genfromtxt(csv, delimiter=",", names=True)
        assert set(run.OUTPUTS) <= set(data.dtype.names)
        assert len(data) == 501 and data["time"][-1] == 5.0     # every 10 ms, to t_end
    for png in ("fig5_l0_response.png", "fig6_l0_znorm.png",
                "fig7_l1_response.png", "fig8_l1_znorm_mu.png"):
        with open(out / png, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n", png
        assert (out / png).stat().st_size > 20_000, png

    rows = parse_table(out / "table_I.md")
    assert [r["l"] for r in rows] == LEVELS
    for r in rows:
        level = float(r["l"])
        data = np.genfromtxt(out / run.csv_name(level), delimiter=",", names=True)
        assert float(r["z_track sim"]) == float(f"{data['z_track'][-1]:.6g}")
        assert float(r["u_total sim"]) == float(f"{data['u_total'][-1]:.1f}")
        paper_z, paper_u = run.PAPER_TABLE_I[level]
        assert float(r["z_track paper (hardware)"]) == paper_z
        assert float(r["u_total paper (hardware)"]) == paper_u
        rel = float(r["u_total rel. diff"].rstrip(" %")) / 100
        assert abs(rel - (data["u_total"][-1] - paper_u) / paper_u) <= 5e-5   # printed to 0.01 %
