"""Parameter studies of the paper's loop on Dask: a grid and/or Monte Carlo samples, each run
through the native runner's batch mode (`aero-fmu-run --batch`), results streamed to Parquet.

A study is the cartesian product   grid points x samples x l values   (samples: the nominal
configuration alone when there are none). Every run is the paper's loop (50 s at 1 ms by
default) with its start values; per run the runner gives z_track (46), u_total (47) at t_end,
max ||z|| for t >= 5 s, the time with ||z|| > mu0 + mu there, max ||z||/(mu0 + mu), the nine
final estimates, and a status (ok / failed / invalid) with the message of a failed run.

mu0 (Remark 4, Fig. 9) is the bound the paper reads off its l = 0 run: here max ||z|| for
t >= the transient's end of the study's NOMINAL configuration (the FMUs' defaults and the fixed
--param values; no grid or sampled value) at l = 0, computed once per study by the runner and
recorded in study.json, unless --mu0 gives it.

Monte Carlo: per varied parameter, in the order given, N draws from one
numpy.random.Generator(PCG64(seed)): uniform on [-1, 1] or standard normal, then
value = nominal * (1 + spread * draw) (relative, the default) or nominal + spread * draw
(absolute); the nominal is the fixed --param value, else the FMU's start value. The same samples
are used at every grid point and l (common random numbers).

Distribution: Dask. A local cluster by default (dask.distributed.LocalCluster, one
single-threaded worker process per core: nothing to start), or --scheduler tcp://HOST:PORT for
an existing cluster whose scheduler and workers run with this repository on PYTHONPATH and
see the runner and the FMUs at the same paths. Tasks are
batches of runs (--batch-size), one runner process each; a batch that raises is retried
(--retries), and a batch whose worker dies is rescheduled by Dask. The client writes one Parquet
part per finished batch (OUT/parts/part-NNNNN.parquet, atomically), so an interrupted study,
started again with the same options and --out, runs only the batches without a part. At the
end: OUT/results.parquet (all runs, by run id) and the report (OUT/report.md with PNGs).

Run from the repository root:  build/study.sh [OPTIONS]   (or .venv/bin/python -m experiment.study)
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import sys
import time
import tomllib
import zipfile
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

if __package__ in (None, ""):              # run as a script: make `experiment` importable
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from experiment import study_task  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNNER = os.path.join(REPO, "target", "release", "aero-fmu-run")
FMU_DIR = os.path.join(REPO, "target", "fmu")
MODELS = {"Helicopter2DOF": "Helicopter2DOF.fmu",
          "QuantizedAdaptiveController": "QuantizedAdaptiveController.fmu",
          "AeroDAQ": "AeroDAQ.fmu"}
# The plant's physical parameters (eqs. 5-7). g is left out of --vary-plant: it is the site's
# gravitational acceleration, known to 0.1 % anywhere on Earth, not a property of the plant that
# identification gets wrong (vary it explicitly with --vary Helicopter2DOF.g=...).
PLANT_PHYSICAL = ("m", "l_cm", "I_p", "I_y", "D_Vp", "D_Vy", "K_pp", "K_py", "K_yp", "K_yy")
METRICS = ("z_track", "u_total", "z_norm_max", "time_outside", "ratio_max",
           "theta1_hat_1", "theta1_hat_2", "theta1_hat_3", "theta2_hat_1", "theta2_hat_2",
           "beta1_hat_1", "beta1_hat_2", "beta2_hat_1", "beta2_hat_2")
PARAM_PREFIX = "param:"


# --- the study's definition -------------------------------------------------------------
@dataclass
class Dist:
    """One varied parameter: value = nominal * (1 + spread * d) or nominal + spread * d."""
    name: str
    kind: str = "uniform"          # uniform: d ~ U[-1, 1]; normal: d ~ N(0, 1)
    spread: float = 0.2
    relative: bool = True

    def __post_init__(self):
        if self.kind not in ("uniform", "normal"):
            raise ValueError(f"{self.name}: distribution {self.kind!r} is not uniform or normal")
        self.spread = float(self.spread)


@dataclass
class Study:
    out: str = os.path.join("results", "study")
    samples: int = 0
    seed: int = 0
    vary: list[Dist] = field(default_factory=list)
    grid: dict[str, list] = field(default_factory=dict)
    params: dict[str, object] = field(default_factory=dict)
    l: list[float] = field(default_factory=lambda: [1.0])
    stop_time: float = 50.0
    step: float = 1e-3
    transient: float = 5.0
    mu0: float | None = None
    daq: bool = False
    batch_size: int = 100
    fmu_dir: str = FMU_DIR
    runner: str = RUNNER
    scheduler: str | None = None
    workers: int | None = None
    retries: int = 3
    worst: int = 10
    progress: bool = True


def value_text(v) -> str:
    """A start value as the runner reads it: floats in their shortest round-trip form (repr),
    so the runner gets exactly this double."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def model_starts(fmu_dir: str, daq: bool) -> dict[str, dict[str, str]]:
    """model name -> {variable: start text} from each FMU's modelDescription.xml."""
    starts = {}
    for model, file in MODELS.items():
        if model == "AeroDAQ" and not daq:
            continue
        path = os.path.join(fmu_dir, file)
        if not os.path.isfile(path):
            raise SystemExit(f"missing FMU {path} (build the FMUs with build/package.sh)")
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
        starts[model] = {}
        for sv in root.iter("ScalarVariable"):
            for child in sv:
                if "start" in child.attrib:
                    starts[model][sv.get("name")] = child.get("start")
    return starts


def nominal(name: str, study: Study, starts) -> float:
    """The nominal value of a varied parameter: its fixed value, else its FMU start value."""
    if name in study.params:
        return float(study.params[name])
    model, _, var = name.partition(".")
    if var and model in starts:
        found = {model: starts[model][var]} if var in starts[model] else {}
    else:
        found = {m: s[name] for m, s in starts.items() if name in s}
    if not found:
        raise SystemExit(f"{name}: no such parameter with a start value in "
                         f"{', '.join(starts)} (qualify it as Model.NAME)")
    if len(set(found.values())) > 1:
        raise SystemExit(f"{name}: start values differ in {', '.join(found)}; qualify it")
    return float(next(iter(found.values())))


def draw_samples(study: Study, starts) -> dict[str, np.ndarray]:
    """name -> the N sampled values (see the module's docstring)."""
    rng = np.random.Generator(np.random.PCG64(study.seed))
    out = {}
    for d in study.vary:
        x = rng.uniform(-1.0, 1.0, study.samples) if d.kind == "uniform" \
            else rng.standard_normal(study.samples)
        base = nominal(d.name, study, starts)
        out[d.name] = base * (1.0 + d.spread * x) if d.relative else base + d.spread * x
    return out


@dataclass
class Run:
    run: int
    grid: int
    sample: int            # -1: no sampling (the nominal configuration)
    l: float
    values: dict           # the grid's and the sample's start values of this run


def plan(study: Study, starts) -> list[Run]:
    if study.vary and study.samples < 1:
        raise SystemExit("--vary needs --samples N >= 1")
    samples = draw_samples(study, starts)
    names = list(study.grid)
    points = list(itertools.product(*(study.grid[n] for n in names))) if names else [()]
    sample_ids = range(study.samples) if study.vary else [-1]
    runs = []
    for g, point in enumerate(points):
        for s in sample_ids:
            for l in study.l:
                values = dict(zip(names, point))
                if s >= 0:
                    values.update({n: float(v[s]) for n, v in samples.items()})
                runs.append(Run(len(runs), g, s, float(l), values))
    return runs


def run_line(r: Run) -> str:
    return " ".join([str(r.run), value_text(r.l)] + [f"{n}={value_text(v)}" for n, v in r.values.items()])


def runner_args(study: Study, mu0: float) -> list[str]:
    args = ["--fmu-dir", study.fmu_dir, "--stop-time", value_text(float(study.stop_time)),
            "--step", value_text(float(study.step)), "--transient", value_text(float(study.transient)),
            "--mu0", value_text(float(mu0))]
    if study.daq:
        args.append("--daq")
    for n, v in study.params.items():
        args += ["--param", f"{n}={value_text(v)}"]
    return args


def parse_output(text: str) -> list[dict]:
    lines = text.splitlines()
    header = lines[0].split("\t")
    rows = []
    for line in lines[1:]:
        f = dict(zip(header, line.split("\t")))
        row = {"run": int(f["id"]), "status": f["status"], "message": f.get("message", ""),
               "loop_ms": float(f["loop_ms"])}
        row.update({m: float(f[m]) for m in METRICS})
        rows.append(row)
    return rows


def compute_mu0(study: Study) -> float:
    """max ||z|| for t >= transient of the nominal configuration at l = 0, by the runner."""
    out = study_task.run_batch(study.runner, runner_args(study, 0.0), ["0 0"])
    row = parse_output(out)[0]
    if row["status"] != "ok" or not math.isfinite(row["z_norm_max"]):
        raise SystemExit(f"mu0: the nominal l = 0 run gave {row['status']}: {row['message']}")
    return row["z_norm_max"]


# --- Parquet --------------------------------------------------------------------------
def batch_table(runs: list[Run], rows: list[dict], batch: int, value_names: list[str]):
    import pyarrow as pa
    by_run = {r.run: r for r in runs}
    cols = {"run": pa.array([x["run"] for x in rows], pa.int64()),
            "batch": pa.array([batch] * len(rows), pa.int64()),
            "grid": pa.array([by_run[x["run"]].grid for x in rows], pa.int64()),
            "sample": pa.array([by_run[x["run"]].sample for x in rows], pa.int64()),
            "l": pa.array([by_run[x["run"]].l for x in rows], pa.float64()),
            "status": pa.array([x["status"] for x in rows], pa.string())}
    for m in METRICS:
        cols[m] = pa.array([x[m] for x in rows], pa.float64())
    for n in value_names:
        cols[PARAM_PREFIX + n] = pa.array([by_run[x["run"]].values.get(n) for x in rows])
    cols["loop_ms"] = pa.array([x["loop_ms"] for x in rows], pa.float64())
    cols["message"] = pa.array([x["message"] for x in rows], pa.string())
    return pa.table(cols)


def write_part(path: str, table):
    import pyarrow.parquet as pq
    tmp = path + ".tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def read_results(out: str):
    import pyarrow as pa
    import pyarrow.parquet as pq
    parts = sorted(f for f in os.listdir(os.path.join(out, "parts")) if f.endswith(".parquet"))
    tables = [pq.read_table(os.path.join(out, "parts", f)) for f in parts]
    return pa.concat_tables(tables).sort_by("run") if tables else None


# --- running it -------------------------------------------------------------------------
def fingerprint(study: Study, lines: list[str], mu0: float) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(runner_args(study, mu0)).encode())
    h.update(str(study.batch_size).encode())
    for line in lines:
        h.update(line.encode() + b"\n")
    return h.hexdigest()


class Progress:
    """Runs done, runs/s and ETA on stderr (tqdm)."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=done, unit="run", dynamic_ncols=True,
                            smoothing=0.1, file=sys.stderr)

    def update(self, n: int):
        if self.bar:
            self.bar.update(n)

    def close(self):
        if self.bar:
            self.bar.close()


def open_client(study: Study):
    import logging
    from dask.distributed import Client, LocalCluster
    logging.getLogger("distributed").setLevel(logging.ERROR)
    if study.scheduler:
        return Client(study.scheduler, timeout="20s"), None
    cluster = LocalCluster(n_workers=study.workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_study(study: Study, on_batch: Callable[[int], None] | None = None, log=print) -> dict:
    """Runs (or resumes) the study; returns its metadata (also in OUT/study.json). `on_batch`
    is called with the batch number after each part is written (tests interrupt through it)."""
    starts = model_starts(study.fmu_dir, study.daq)
    if not os.path.isfile(study.runner):
        raise SystemExit(f"missing {study.runner} (build it with build/package.sh)")
    runs = plan(study, starts)
    lines = [run_line(r) for r in runs]
    os.makedirs(os.path.join(study.out, "parts"), exist_ok=True)
    meta_path = os.path.join(study.out, "study.json")
    old = json.load(open(meta_path)) if os.path.isfile(meta_path) else None

    mu0_source = "given (--mu0)" if study.mu0 is not None else \
        "max ||z|| for t >= transient, nominal configuration, l = 0 (runner)"
    if study.mu0 is not None:
        mu0 = float(study.mu0)
    elif old and old.get("mu0_source", "").startswith("max"):
        mu0 = old["mu0"]           # the same nominal run: the fingerprint below checks it
    else:
        mu0 = compute_mu0(study)
    fp = fingerprint(study, lines, mu0)
    if old and old["fingerprint"] != fp:
        raise SystemExit(f"{study.out} holds another study (different runs or options): "
                         "choose another --out or remove it")
    batches = [list(range(i, min(i + study.batch_size, len(runs))))
               for i in range(0, len(runs), study.batch_size)]
    value_names = list(dict.fromkeys(n for r in runs for n in r.values))
    meta = {"fingerprint": fp, "runs": len(runs), "batches": len(batches),
            "batch_size": study.batch_size, "mu0": mu0, "mu0_source": mu0_source,
            "runner_args": runner_args(study, mu0), "values": value_names,
            "study": {**asdict(study), "vary": [asdict(d) for d in study.vary]}}
    if old is None:
        with open(meta_path + ".tmp", "w") as f:
            json.dump(meta, f, indent=1)
        os.replace(meta_path + ".tmp", meta_path)

    part = lambda b: os.path.join(study.out, "parts", f"part-{b:05d}.parquet")  # noqa: E731
    todo = [b for b in range(len(batches)) if not os.path.isfile(part(b))]
    done_runs = sum(len(batches[b]) for b in range(len(batches)) if b not in set(todo))
    log(f"study {study.out}: {len(runs)} run(s) in {len(batches)} batch(es) of {study.batch_size}, "
        f"{len(batches) - len(todo)} done before, mu0 = {mu0:.6g}", file=sys.stderr)
    started = time.perf_counter()
    failed_batches = {}
    if todo:
        from dask.distributed import as_completed
        client, cluster = open_client(study)
        progress = Progress(len(runs), done_runs, study.progress)
        try:
            args = runner_args(study, mu0)
            futures = {}
            for b in todo:
                f = client.submit(study_task.run_batch, study.runner, args, [lines[i] for i in batches[b]],
                                  key=f"aero-study-{fp[:12]}-{b:05d}", retries=study.retries, pure=False)
                futures[f] = b
            for f in as_completed(list(futures)):
                b = futures[f]
                # Not "finished" yet need not mean failed: a batch whose result sat on a worker
                # that died since it finished is "lost", and the scheduler computes it again;
                # result() waits for that, and raises only for a real failure.
                try:
                    output = f.result()
                except Exception as e:  # noqa: BLE001 - any failure of the batch is its result
                    failed_batches[b] = repr(e)
                    continue
                rows = parse_output(output)
                write_part(part(b), batch_table([runs[i] for i in batches[b]], rows, b, value_names))
                progress.update(len(rows))
                f.release()
                if on_batch:
                    on_batch(b)
        finally:
            progress.close()
            client.close()
            if cluster:
                cluster.close()
    elapsed = time.perf_counter() - started
    if failed_batches:
        raise SystemExit(f"{len(failed_batches)} batch(es) failed after {study.retries} retries "
                         f"(run the study again to retry them): "
                         + "; ".join(f"{b}: {e}" for b, e in list(failed_batches.items())[:3]))
    table = read_results(study.out)
    import pyarrow.parquet as pq
    pq.write_table(table, os.path.join(study.out, "results.parquet"))
    meta["last_session"] = {"batches_run": len(todo), "wall_s": elapsed,
                            "runs_per_s": (len(runs) - done_runs) / elapsed if todo and elapsed > 0 else None}
    with open(meta_path + ".tmp", "w") as f:
        json.dump(meta, f, indent=1)
    os.replace(meta_path + ".tmp", meta_path)
    return meta


# --- command line -----------------------------------------------------------------------
def parse_vary(text: str) -> Dist:
    """NAME=DIST:SPREAD[:abs], e.g. Helicopter2DOF.m=uniform:0.2 (±20 %), I_p=normal:0.05
    (sigma 5 %), pitch=uniform:0.01:abs (±0.01)."""
    name, _, spec = text.partition("=")
    parts = spec.split(":")
    if not name or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] not in ("abs", "rel")):
        raise argparse.ArgumentTypeError(f"--vary {text!r}: expected NAME=uniform|normal:SPREAD[:abs]")
    return Dist(name, parts[0], float(parts[1]), len(parts) == 2 or parts[2] == "rel")


def parse_value(text: str):
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text, text)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", help="a TOML file with the study (keys as the options, with "
                   "underscores; [vary] NAME = {dist, spread, relative}, [grid] NAME = [..], "
                   "[params] NAME = value); options given on the command line win")
    p.add_argument("--out", help="the study's directory (results/study)")
    p.add_argument("--samples", type=int, help="Monte Carlo samples N (0)")
    p.add_argument("--seed", type=int, help="seed of numpy's Generator (0)")
    p.add_argument("--vary", type=parse_vary, action="append", default=[], metavar="NAME=DIST:SPREAD[:abs]",
                   help="a sampled parameter: uniform (d in [-1, 1]) or normal (sigma), relative "
                        "to the nominal value unless :abs (repeatable)")
    p.add_argument("--vary-plant", metavar="DIST:SPREAD",
                   help="--vary on every physical plant parameter, " + ", ".join(PLANT_PHYSICAL)
                        + " (not g), e.g. uniform:0.2")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="a grid axis (repeatable; the grid is the product of the axes)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed start value for every run, as aero-fmu-run --param (repeatable)")
    p.add_argument("--l", type=float, nargs="+", help="quantization intervals l1 = l2 = l (1)")
    p.add_argument("--stop-time", type=float, help="simulated time [s] (50)")
    p.add_argument("--step", type=float, help="communication step [s] (0.001)")
    p.add_argument("--transient", type=float, help="the bound is judged from here on [s] (5)")
    p.add_argument("--mu0", type=float, help="mu0 of Remark 4 (default: from the nominal l = 0 run)")
    p.add_argument("--daq", action="store_true", default=None,
                   help="the 3-FMU loop with <fmu-dir>/AeroDAQ.fmu")
    p.add_argument("--batch-size", type=int, help="runs per Dask task (100)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of an existing Dask scheduler "
                   "(default: a local cluster, one single-threaded worker process per core)")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster (all cores)")
    p.add_argument("--retries", type=int, help="retries of a batch that raises (3)")
    p.add_argument("--worst", type=int, help="worst runs listed in the report (10)")
    p.add_argument("--fmu-dir", help="directory with the .fmu files (target/fmu)")
    p.add_argument("--runner", help="the aero-fmu-run binary (target/release/aero-fmu-run)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--report-only", action="store_true", help="only (re)write the report of --out")
    return p


def study_from(a: argparse.Namespace) -> Study:
    s = Study()
    if a.config:
        with open(a.config, "rb") as f:
            cfg = tomllib.load(f)
        vary = cfg.pop("vary", {})
        s.vary = [Dist(n, **({"kind": d.pop("dist", "uniform")} | d)) for n, d in vary.items()]
        for key, v in cfg.items():
            if not hasattr(s, key) or key == "vary":
                raise SystemExit(f"{a.config}: unknown key {key!r}")
            setattr(s, key, v)
    for key in ("out", "samples", "seed", "l", "stop_time", "step", "transient", "mu0", "daq",
                "batch_size", "scheduler", "workers", "retries", "worst", "fmu_dir", "runner"):
        if getattr(a, key) is not None:
            setattr(s, key, getattr(a, key))
    if a.vary_plant:
        kind, _, spread = a.vary_plant.partition(":")
        s.vary += [Dist(f"Helicopter2DOF.{n}", kind, float(spread)) for n in PLANT_PHYSICAL]
    s.vary += a.vary
    for g in a.grid:
        n, _, vals = g.partition("=")
        s.grid[n] = [parse_value(v) for v in vals.split(",")]
    for p in a.param:
        n, _, v = p.partition("=")
        s.params[n] = parse_value(v)
    if a.no_progress:
        s.progress = False
    s.l = [float(x) for x in s.l]
    return s


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    study = study_from(a)
    from experiment import study_report
    if not a.report_only:
        t0 = time.perf_counter()
        meta = run_study(study)
        print(f"{meta['runs']} run(s): {meta['last_session']['batches_run']} batch(es) run in "
              f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    report = study_report.write_report(study.out, worst=study.worst)
    print(f"wrote {os.path.join(study.out, 'results.parquet')}, {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
