"""Calibrate one documented set of hardware-like effects on the l = 0 hardware row
of Table I only, then predict the l = 0.1 ... 1.5 rows without touching it.

The set has two parameters for the row's two numbers:
- Coulomb friction F on both axes (Helicopter2DOF.coulomb_pitch = coulomb_yaw = F, rad/s²,
  smoothed by tanh(ω/ω_s) with the default ω_s): it sets the tracking error, and raises the
  voltage use a little;
- a common scale k of the four thrust-torque gains K_pp, K_py, K_yp, K_yy of the true plant
  (the controller keeps its initial estimates β̂(0) = the nominal gains): the hardware used
  less voltage than the ideal simulation (6429 against 6528 V²s), which friction, sensor noise
  and encoder quantization all raise; only a plant that makes more torque per volt than the
  estimates say lowers it, and k changes the tracking error hardly at all.
The two are found by least squares on log(z_track / 0.0110) and log(u_total / 6429) through the
native runner (aero-fmu-run --batch), 50 s at 1 ms as in the paper. Then every l of Table I is
run with them; nothing is refitted. μ0 of Fig. 9 is max ||z|| for t >= 5 s of the calibrated
l = 0 run (the paper takes μ0 = max ||z|| from its l = 0 hardware plot; the first 5 s are left
out here as the studies do, because x(0) = 0 with a moving reference starts at ||z|| = 0.22).

Writes OUT/calibration.json, OUT/calibration.md (the table of predicted beside measured),
OUT/table.png and OUT/fig9_analogue.png.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile

if __package__ in (None, ""):
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from experiment.study import FMU_DIR, RUNNER, model_starts, parse_output  # noqa: E402
from experiment.study_rerun import csv_run, plot_bound  # noqa: E402
from experiment.study_task import run_batch  # noqa: E402

PLANT = "Helicopter2DOF"
GAINS = ["K_pp", "K_py", "K_yp", "K_yy"]
LEVELS = [0.0, 0.1, 0.5, 1.0, 1.5]
# Table I, hardware rows.
MEASURED = {
    "z_track": [0.0110, 0.0116, 0.0114, 0.0116, 0.0121],
    "u_total": [6429.0, 6444.0, 6365.0, 6367.0, 6328.0],
}
TRANSIENT = 5.0


def effect_params(friction: float, scale: float, nominal: dict[str, str]) -> list[str]:
    """The set's start values: F on both axes, the four gains scaled from their nominal values."""
    friction, scale = float(friction), float(scale)
    out = [f"{PLANT}.coulomb_pitch={friction!r}", f"{PLANT}.coulomb_yaw={friction!r}"]
    out += [f"{PLANT}.{g}={float(nominal[g]) * scale!r}" for g in GAINS]
    return out


def batch(runner: str, fmu_dir: str, runs: list[tuple[float, list[str]]], mu0: float = 0.0) -> list[dict]:
    """One runner process for all `runs` (l, start values): their metrics, in order."""
    lines = [f"{i} {l!r} {' '.join(p)}" for i, (l, p) in enumerate(runs)]
    args = ["--fmu-dir", fmu_dir, "--mu0", repr(mu0), "--transient", repr(TRANSIENT)]
    rows = parse_output(run_batch(runner, args, lines))
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        raise SystemExit(f"calibration run failed: {bad[0]['message']}")
    return rows


def calibrate(runner: str, fmu_dir: str, starts: dict[str, str]) -> tuple[float, float, int]:
    from scipy.optimize import least_squares
    evaluations = 0

    def residual(p):
        nonlocal evaluations
        evaluations += 1
        (row,) = batch(runner, fmu_dir, [(0.0, effect_params(p[0], p[1], starts))])
        return [math.log(row["z_track"] / MEASURED["z_track"][0]), math.log(row["u_total"] / MEASURED["u_total"][0])]

    fit = least_squares(residual, x0=[0.3, 1.1], bounds=([0.0, 0.5], [3.0, 2.0]), diff_step=1e-4, xtol=1e-10, ftol=1e-12)
    if not fit.success or max(abs(r) for r in fit.fun) > 1e-4:
        raise SystemExit(f"calibration did not converge: {fit.message}, residuals {fit.fun}")
    return float(fit.x[0]), float(fit.x[1]), evaluations


def plot_table(path: str, ideal: list[dict], predicted: list[dict]):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, key, label in zip(axes, ["z_track", "u_total"], ["$z_{track}$ [rad²s]", "$u_{total}$ [V²s]"]):
        ax.plot(LEVELS, MEASURED[key], "ks-", label="hardware (Table I)")
        ax.plot(LEVELS, [r[key] for r in predicted], "C3o-", label="calibrated on l = 0, predicted")
        ax.plot(LEVELS, [r[key] for r in ideal], "C0^--", label="ideal simulation")
        ax.axvline(0.0, color="0.8", lw=6, zorder=0)
        ax.set(xlabel="quantization interval $l_k$ [V]", ylabel=label)
        if key == "z_track":
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Table I: hardware, ideal simulation and the l = 0 calibration (grey: the fitted row)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="results/calibration")
    p.add_argument("--fmu-dir", default=FMU_DIR)
    p.add_argument("--runner", default=RUNNER)
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    starts = model_starts(a.fmu_dir, daq=False)[PLANT]
    friction, scale, evaluations = calibrate(a.runner, a.fmu_dir, starts)
    params = effect_params(friction, scale, starts)
    (l0,) = batch(a.runner, a.fmu_dir, [(0.0, params)])
    mu0 = l0["z_norm_max"]
    predicted = batch(a.runner, a.fmu_dir, [(l, params) for l in LEVELS], mu0)
    ideal = batch(a.runner, a.fmu_dir, [(l, []) for l in LEVELS])
    rel = {k: [r[k] / m - 1.0 for r, m in zip(predicted, MEASURED[k])] for k in MEASURED}
    result = {"coulomb_friction": friction, "thrust_gain_scale": scale, "evaluations": evaluations,
              "params": params, "mu0": mu0, "levels": LEVELS, "measured": MEASURED,
              "predicted": {k: [r[k] for r in predicted] for k in ("z_track", "u_total", "z_norm_max", "time_outside", "ratio_max")},
              "ideal": {k: [r[k] for r in ideal] for k in ("z_track", "u_total")},
              "relative_error": rel}
    with open(os.path.join(a.out, "calibration.json"), "w") as f:
        json.dump(result, f, indent=1)

    rows = ["| | " + " | ".join(f"l = {l:g}" for l in LEVELS) + " |", "|---|" + "---:|" * len(LEVELS)]
    for key, fmt in (("z_track", "{:.4f}"), ("u_total", "{:.0f}")):
        rows.append(f"| {key}, hardware | " + " | ".join(fmt.format(v) for v in MEASURED[key]) + " |")
        rows.append(f"| {key}, predicted | " + " | ".join(fmt.format(r[key]) for r in predicted) + " |")
        rows.append(f"| {key}, predicted / hardware − 1 | " + " | ".join(f"{e:+.1%}" for e in rel[key]) + " |")
        rows.append(f"| {key}, ideal simulation | " + " | ".join(("{:.3g}" if key == "z_track" else fmt).format(r[key]) for r in ideal) + " |")
    rows.append("| time with ‖z‖ > μ0 + μ after 5 s [s], predicted | " + " | ".join(f"{r['time_outside']:.3f}" for r in predicted) + " |")
    text = (f"Calibrated on l = 0 ({evaluations} runs): Coulomb friction F = {friction:.4g} rad/s² on both axes, "
            f"thrust gains × {scale:.4g}; μ0 = {mu0:.4g}.\n\n" + "\n".join(rows) + "\n")
    with open(os.path.join(a.out, "calibration.md"), "w") as f:
        f.write(text)
    print(text)

    plot_table(os.path.join(a.out, "table.png"), ideal, predicted)
    with tempfile.TemporaryDirectory() as tmp:
        _, r = csv_run(a.runner, a.fmu_dir, 1.0, params, tmp)
    plot_bound(os.path.join(a.out, "fig9_analogue.png"), r, mu0,
               f"Fig. 9 analogue: calibrated plant, l = 1 (F = {friction:.3g} rad/s², gains × {scale:.3g})")
    print(f"wrote {a.out}/calibration.json, calibration.md, table.png, fig9_analogue.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
