"""Shared fixtures: where the FMUs are, and the repository root on sys.path.

The FMUs are built by build/package.sh into target/fmu (override with FMU_DIR). If they are
missing every test that needs them *fails* with an explanation instead of being skipped, so a
green run always means the FMUs were exercised.
"""
from __future__ import annotations

import os
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if REPO not in sys.path:
    sys.path.insert(0, REPO)          # `experiment` is imported from the repository root

from experiment import cosim  # noqa: E402

FMU_DIR = os.environ.get("FMU_DIR", os.path.join(REPO, "target", "fmu"))


def _fmu(name: str) -> str:
    path = os.path.join(FMU_DIR, name)
    if not os.path.isfile(path):
        pytest.fail(f"{path} does not exist: build the FMUs first with build/package.sh "
                    f"(or point FMU_DIR at a directory holding {name})", pytrace=False)
    return path


@pytest.fixture(scope="session")
def fmu_dir() -> str:
    _fmu(cosim.PLANT_FILE)
    _fmu(cosim.CONTROLLER_FILE)
    return FMU_DIR


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    return _fmu(cosim.PLANT_FILE)


@pytest.fixture(scope="session")
def ctrl_fmu() -> str:
    return _fmu(cosim.CONTROLLER_FILE)


def pytest_terminal_summary(terminalreporter):
    import run_report
    if run_report.LINES:
        terminalreporter.section("measurements")
        for line in run_report.LINES:
            terminalreporter.write_line(line)
