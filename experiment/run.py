"""Main job: the paper's Section IV experiment, co-simulated with the two FMUs.

For each quantization interval l (l1 = l2 = l, u_k0 = 0, eq. 8) the closed loop is run for
50 s with the paper's scenario (the FMUs' defaults). Written to --out:

  closed_loop_l<l>.csv     time series (every --record-every communication steps)
  fig5_l0_response.png     l = 0: pitch & reference, yaw, pitch error, inputs   (paper Fig. 5)
  fig6_l0_znorm.png        l = 0: ||z||                                          (paper Fig. 6)
  fig7_l1_response.png     l = 1: as Fig. 5, quantized inputs                    (paper Fig. 7)
  fig8_l1_znorm_mu.png     l = 1: ||z|| and the bound mu of eq. (45)             (paper Fig. 8)
  table_I.md               z_track (46) and u_total (47) at t = 50 s beside the paper's Table I

Run from the repository root:  .venv/bin/python -m experiment.run   (or experiment/run.py)
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

if __package__ in (None, ""):              # run as a script: make `experiment` importable
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from experiment import cosim, coupling  # noqa: E402

# Table I of the paper, measured on the Quanser Aero (not simulated): l -> (z_track, u_total)
PAPER_TABLE_I = {0.0: (0.0110, 6429.0), 0.1: (0.0116, 6444.0), 0.5: (0.0114, 6365.0),
                 1.0: (0.0116, 6367.0), 1.5: (0.0121, 6328.0)}

OUTPUTS = cosim.STATES + ("pitch_ref", "yaw_ref", "u1", "u2", "u1_unquantized", "u2_unquantized",
                          "z1", "z2", "z3", "z4", "z_norm", "mu", "z_track", "u_total")
BOUND_FROM = 5.0        # ||z|| <= mu is checked from here on (the transient leaves it, Sec. IV-B)


def csv_name(level: float) -> str:
    return f"closed_loop_l{level:g}.csv"


class Progress:
    """The sweep's progress bar on stderr (tqdm): the completed fractions of all runs summed, so
    that runs in parallel workers advance it together, with the elapsed time and the ETA; above
    it a line as each run finishes. `run_sweep` calls it in this process with what the workers
    report. Off a terminal the bar is redrawn every 10 s, so that a log gets a few lines."""

    def __init__(self, levels, stream=sys.stderr):
        from tqdm import tqdm
        self.fraction = {float(a): 0.0 for a in levels}
        self.stream = stream
        self.bar = tqdm(total=len(self.fraction), desc="sweep", file=stream, dynamic_ncols=True,
                        mininterval=0.1 if stream.isatty() else 10.0, smoothing=0.0,
                        postfix=self._done(), bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                                                         "[{elapsed}<{remaining}{postfix}]")

    def _done(self) -> str:
        return f"{sum(f >= 1.0 for f in self.fraction.values())}/{len(self.fraction)} runs done"

    def __call__(self, level: float, fraction: float):
        old, self.fraction[level] = self.fraction[level], fraction
        # Summed afresh, not by increments, whose rounding would leave the end short of 100 %.
        self.bar.n = sum(self.fraction.values())
        if fraction >= 1.0 > old:
            # The workers' reports are read every 0.2 s (run_sweep): the time is the sweep's
            # when this process learnt of the end, not the run's own duration.
            elapsed = self.bar.format_interval(self.bar.format_dict["elapsed"])
            self.bar.set_postfix_str(self._done(), refresh=False)
            self.bar.write(f"l={level:g}: 100% at {elapsed}", file=self.stream)
        else:
            self.bar.update(0)

    def close(self):
        self.bar.close()


def table_rows(results: dict) -> list[dict]:
    rows = []
    for level, r in results.items():
        late = r["time"] >= BOUND_FROM
        paper = PAPER_TABLE_I.get(level)
        z_track, u_total = float(r["z_track"][-1]), float(r["u_total"][-1])
        rows.append(dict(
            l=level, z_track=z_track, u_total=u_total,
            z_track_paper=paper[0] if paper else None, u_total_paper=paper[1] if paper else None,
            u_total_rel=(u_total - paper[1]) / paper[1] if paper else None,
            z_max_late=float(r["z_norm"][late].max()) if late.any() else float("nan"),
            mu=float(r["mu"][-1])))
    return rows


def write_table(path: str, rows: list[dict], stop_time: float, step: float):
    def f(v, fmt):
        return "—" if v is None else format(v, fmt)
    lines = [
        f"# Table I: total tracking error and voltage use, t = {stop_time:g} s",
        "",
        f"Simulated: co-simulation of the two FMUs, communication step {step:g} s, paper scenario "
        "(Sec. IV), l1 = l2 = l, u_k0 = 0. z_track is eq. (46) (z1² + z2² integrated, rad²·s), "
        "u_total is eq. (47) (applied q(u)² integrated, V²·s). The paper's values were measured "
        "on the Quanser Aero hardware, with sensor noise and unmodelled dynamics, so its z_track "
        "is not expected to match a noise-free simulation; u_total is dominated by the voltage "
        "needed to follow the reference and is comparable.",
        "",
        "| l | z_track sim | z_track paper (hardware) | u_total sim | u_total paper (hardware) "
        f"| u_total rel. diff | max ‖z‖ for t ≥ {BOUND_FROM:g} s | μ (eq. 45) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rel = None if r["u_total_rel"] is None else f"{100 * r['u_total_rel']:+.2f} %"
        lines.append(f"| {r['l']:g} | {r['z_track']:.6g} | {f(r['z_track_paper'], '.4f')} "
                     f"| {r['u_total']:.1f} | {f(r['u_total_paper'], '.0f')} | {rel or '—'} "
                     f"| {r['z_max_late']:.4g} | {r['mu']:.4g} |")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")


def plot_response(path: str, r: np.ndarray, title: str):
    """Paper Figs. 5 / 7: 1) pitch & reference, 2) yaw, 3) pitch error, 4) inputs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, deg = r["time"], np.degrees
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True, constrained_layout=True)
    ax[0].plot(t, deg(r["pitch_ref"]), "k--", lw=1.2, label="reference $x_{r1}$")
    ax[0].plot(t, deg(r["pitch"]), "C3", lw=1.2, label="pitch $\\vartheta$")
    ax[0].set_ylabel("pitch [deg]")
    ax[0].set_title("1) Pitch angle")
    ax[1].plot(t, deg(r["yaw_ref"]), "k--", lw=1.2, label="reference $x_{r2}$")
    ax[1].plot(t, deg(r["yaw"]), "C3", lw=1.2, label="yaw $\\psi$")
    ax[1].set_ylabel("yaw [deg]")
    ax[1].set_title("2) Yaw angle")
    ax[2].plot(t, deg(r["pitch"] - r["pitch_ref"]), "C3", lw=1.0, label="$\\vartheta - x_{r1}$")
    ax[2].set_ylabel("pitch error [deg]")
    ax[2].set_title("3) Pitch angle error")
    ax[3].plot(t, r["u1"], "C0", lw=0.8, label="$q(u_1)$ main motor")
    ax[3].plot(t, r["u2"], "C1", lw=0.8, label="$q(u_2)$ tail motor")
    ax[3].set_ylabel("input [V]")
    ax[3].set_title("4) Inputs applied to the plant")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=9)
    ax[3].set_xlim(t[0], t[-1])
    fig.suptitle(title, fontsize=13)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_znorm(path: str, r: np.ndarray, title: str, with_mu: bool):
    """Paper Figs. 6 / 8: ||z|| (log scale, so the transient and the bound are both legible)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = r["time"]
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    ax.semilogy(t, np.maximum(r["z_norm"], 1e-12), "C3", lw=0.9, label="$\\|z\\|$")
    if with_mu:
        mu = float(r["mu"][-1])
        ax.axhline(mu, color="k", ls="--", lw=1.2, label=f"bound $\\mu$ = {mu:.4f} (eq. 45)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("$\\|z\\|$  (z1, z2 [rad], z3, z4 [rad/s])")
    ax.set_xlim(t[0], t[-1])
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


FIGURES = {  # l -> (response figure, ||z|| figure, paper numbers, bound plotted)
    0.0: ("fig5_l0_response.png", "fig6_l0_znorm.png", (5, 6), False),
    1.0: ("fig7_l1_response.png", "fig8_l1_znorm_mu.png", (7, 8), True),
}


def parser() -> argparse.ArgumentParser:
    """The main job's options; their defaults are the paper's scenario."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--stop-time", type=float, default=50.0, help="simulated time [s] (50)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step [s] (1e-3)")
    p.add_argument("--l", type=float, nargs="+", default=[0.0, 0.1, 0.5, 1.0, 1.5],
                   help="quantization intervals l1 = l2 = l to sweep [V]")
    p.add_argument("--out", default="results", help="output directory (results/)")
    p.add_argument("--fmi", choices=("2", "3"), default="2",
                   help="FMI version of the FMUs to run: 2 (target/fmu) or 3 (target/fmu/fmi3), "
                        "the same models; the results are the same to the bit (2)")
    p.add_argument("--fmu-dir", default=None,
                   help="directory with the two .fmu files (target/fmu, or target/fmu/fmi3 "
                        "with --fmi 3)")
    p.add_argument("--record-every", type=int, default=10,
                   help="write every n-th communication point to the CSVs (10 = 10 ms)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes for the sweep (2)")
    return p


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    if a.fmu_dir is None:
        a.fmu_dir = os.path.join("target", "fmu", *(["fmi3"] if a.fmi == "3" else []))

    plant_path = os.path.join(a.fmu_dir, cosim.PLANT_FILE)
    ctrl_path = os.path.join(a.fmu_dir, cosim.CONTROLLER_FILE)
    missing = [x for x in (plant_path, ctrl_path) if not os.path.isfile(x)]
    if missing:
        print("missing FMU(s): " + ", ".join(missing) + " (build them with build/package.sh)",
              file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)

    levels = list(dict.fromkeys(float(x) for x in a.l))
    print(f"sweep l = {', '.join(f'{x:g}' for x in levels)}: {a.stop_time:g} s at "
          f"h = {a.step:g} s, FMI {a.fmi}.0, {a.workers} worker(s)", file=sys.stderr)
    t0 = time.perf_counter()
    progress = Progress(levels)
    try:
        results = cosim.run_sweep(plant_path, ctrl_path, levels, workers=a.workers,
                                  progress=progress, stop_time=a.stop_time, step=a.step,
                                  outputs=OUTPUTS, record_every=a.record_every)
    finally:
        progress.close()
    elapsed = time.perf_counter() - t0

    written = []
    for level, r in results.items():
        path = os.path.join(a.out, csv_name(level))
        coupling.write_csv(path, r, digits=10)
        written.append(path)
    for level, (resp, znorm, (fa, fb), with_mu) in FIGURES.items():
        if level not in results:
            continue
        kind = "without quantization" if level == 0 else f"with quantization, $l_k$ = {level:g} V"
        plot_response(os.path.join(a.out, resp), results[level],
                      f"Fig. {fa}: closed loop {kind} (co-simulation)")
        plot_znorm(os.path.join(a.out, znorm), results[level],
                   f"Fig. {fb}: norm of z {kind}" + (" and the bound μ" if with_mu else ""),
                   with_mu)
        written += [os.path.join(a.out, resp), os.path.join(a.out, znorm)]
    table = os.path.join(a.out, "table_I.md")
    rows = table_rows(results)
    write_table(table, rows, a.stop_time, a.step)
    written.append(table)

    print(f"{len(levels)} run(s) of {a.stop_time:g} s in {elapsed:.1f} s")
    for r in rows:
        print(f"  l={r['l']:g}: z_track={r['z_track']:.6g} u_total={r['u_total']:.1f}")
    print("wrote:")
    for w in written:
        print("  " + w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
