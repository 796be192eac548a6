"""docs/writing-an-fmu.md, followed as a new user types it: its code blocks become a crate in a
scratch directory (with AERO replaced by this checkout), its commands build and package it, and
the FMUs it promises validate and simulate to what it says (x(5) = exp(-5))."""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess

from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import REPO

GUIDE = os.path.join(REPO, "docs", "writing-an-fmu.md")


def blocks(language: str) -> list[str]:
    with open(GUIDE) as f:
        return [b for lang, b in re.findall(r"```(\w+)\n(.*?)```", f.read(), re.S) if lang == language]


def run(command: str, cwd: str):
    # The guide's crate is a workspace of its own, outside this repository's.
    subprocess.run(command, shell=True, cwd=cwd, check=True, env={**os.environ, "CARGO_TARGET_DIR": os.path.join(cwd, "target")})


def test_the_guide_makes_fmus_that_fmpy_simulates(tmp_path):
    shell = blocks("sh")
    assert shell[0].strip() == "cargo new --lib decay && cd decay"
    run("cargo new --lib decay --quiet", str(tmp_path))
    crate = os.path.join(tmp_path, "decay")
    (toml,) = blocks("toml")
    model, package = blocks("rust")
    with open(os.path.join(crate, "Cargo.toml"), "w") as f:
        f.write(toml.replace("AERO", REPO) + "\n[workspace]\n")
    with open(os.path.join(crate, "src", "lib.rs"), "w") as f:
        f.write(model)
    # The workspace's lock file, so that the crate builds with the dependency versions the
    # workspace is tested with (cargo keeps those it needs and drops the rest).
    shutil.copy(os.path.join(REPO, "Cargo.lock"), os.path.join(crate, "Cargo.lock"))
    os.makedirs(os.path.join(crate, "examples"))
    with open(os.path.join(crate, "examples", "package.rs"), "w") as f:
        f.write(package)
    for line in shell[1].strip().splitlines():
        run(line, crate)
    fmi2, fmi3 = os.path.join(crate, "fmus", "Decay.fmu"), os.path.join(crate, "fmus", "fmi3", "Decay.fmu")
    for fmu in (fmi2, fmi3):
        assert validate_fmu(fmu) == []
        # What `fmpy simulate` runs: Co-Simulation, to the experiment's stop time 5 s.
        result = simulate_fmu(fmu)
        assert abs(result["x"][-1] - math.exp(-5)) < 1e-12
    (python,) = blocks("python")
    scope: dict = {}
    exec(python.replace('"fmus/', f'"{crate}/fmus/'), scope)
    assert abs(scope["result"]["x"][-1] - math.exp(-5)) < 1e-6
