"""The Reference FMUs re-exported with fmu-core (examples/): each passes fmpy's validation, its
Model Exchange run with fmpy's fixed-step Euler agrees with the same run of the Reference FMU
(examples/reference/*.csv, made by examples/reference/generate.py from Reference-FMUs
v0.0.39), and its Co-Simulation run agrees with a solution written here: closed forms for
Dahlquist, Stair and the ball's flights between bounces, scipy for the van der Pol oscillator.

The FMUs are built by build/package.sh into target/fmu/examples (FMI 2.0) and
target/fmu/examples/fmi3 (FMI 3.0).
"""
from __future__ import annotations

import csv
import math
import os

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

import run_report
from conftest import FMU_DIR, REPO

EXAMPLES = ["BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol"]
VERSIONS = {"fmi2": "", "fmi3": "fmi3"}


# What the re-exports leave out: FMI 3.0 BouncingBall's h_ft, an Alias of h in feet, and
# Feedthrough's Enumeration_output, since fmu-core has no aliases and no enumeration types.
NOT_DECLARED = {
    ("BouncingBall", "fmi3"): ["h_ft"],
    ("Feedthrough", "fmi2"): ["Enumeration_output"],
    ("Feedthrough", "fmi3"): ["Enumeration_output"],
}


def fmu(model: str, version: str) -> str:
    path = os.path.join(FMU_DIR, "examples", VERSIONS[version], f"{model}.fmu")
    if not os.path.isfile(path):
        pytest.fail(f"{path} does not exist: build the FMUs first with build/package.sh", pytrace=False)
    return path


def reference(model: str, version: str) -> tuple[list[str], np.ndarray]:
    with open(os.path.join(REPO, "examples", "reference", f"{model}-{version}-me-euler.csv")) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", EXAMPLES)
def test_fmpy_validates(model, version):
    assert validate_fmu(fmu(model, version)) == []


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", EXAMPLES)
def test_model_exchange_agrees_with_the_reference_fmu(model, version):
    """fmpy's Euler at the default step, every recorded row (events included): relative
    1e-12, with an absolute floor of 1e-300 for values at 0 (after a bounce the Reference
    FMU leaves h at the smallest normal double, ours at the 0 its documentation gives)."""
    path = fmu(model, version)
    experiment = read_model_description(path).defaultExperiment
    names, expected = reference(model, version)
    ours_names = {v.name for v in read_model_description(path).modelVariables}
    columns = [i for i, n in enumerate(names) if i == 0 or n in ours_names]
    assert [n for n in names[1:] if n not in ours_names] == NOT_DECLARED.get((model, version), [])
    expected = expected[:, columns]
    h = float(experiment.stepSize)
    result = simulate_fmu(path, fmi_type="ModelExchange", solver="Euler", step_size=h, output_interval=h,
                          start_time=float(experiment.startTime), stop_time=float(experiment.stopTime),
                          output=[names[i] for i in columns[1:]])
    got = np.array([[float(result[names[i]][k]) for i in columns] for k in range(len(result))])
    assert got.shape == expected.shape, f"{got.shape[0]} rows, the Reference FMU's run has {expected.shape[0]}"
    scale = np.maximum(np.maximum(np.abs(got), np.abs(expected)), 1e-300)
    worst = float(np.max(np.abs(got - expected) / scale * (np.abs(got - expected) > 1e-300)))
    run_report.LINES.append(f"{model} {version} ME Euler vs Reference FMU: {len(got)} rows, max relative difference {worst:.1e}")
    assert worst <= 1e-12


def co_simulation(model: str, version: str, stop: float, step: float, output: list[str]):
    return simulate_fmu(fmu(model, version), fmi_type="CoSimulation", start_time=0.0, stop_time=stop,
                        output_interval=step, output=output)


@pytest.mark.parametrize("version", VERSIONS)
def test_dahlquist_co_simulation_is_the_exponential(version):
    r = co_simulation("Dahlquist", version, 10.0, 0.1, ["x"])
    error = np.max(np.abs(r["x"] - np.exp(-r["time"])) / np.exp(-r["time"]))
    run_report.LINES.append(f"Dahlquist {version} CS vs exp(-t): max relative error {error:.1e}")
    assert error < 1e-10


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_co_simulation_counts_the_seconds(version):
    """counter = 1 + floor(t) at every communication point before the event at 9 s, which
    brings it to its max of 10 and ends the simulation."""
    r = co_simulation("Stair", version, 8.5, 0.1, ["counter"])
    assert list(r["counter"]) == [1 + math.floor(t + 1e-9) for t in r["time"]]


def ball(t: float, g: float = -9.81, e: float = 0.7, v_min: float = 0.1) -> tuple[float, float]:
    """The ball's height and velocity at t, from its flights between bounces in closed form."""
    start, h, v = 0.0, 1.0, 0.0
    while True:
        # The time of flight from (h, v) down to h = 0: h + v·s + g·s²/2 = 0.
        s = (-v - math.sqrt(v * v - 2.0 * g * h)) / g
        if t < start + s:
            tau = t - start
            return h + v * tau + 0.5 * g * tau * tau, v + g * tau
        start, h, v = start + s, 0.0, -e * (v + g * s)
        if v < v_min:
            return 0.0, 0.0


@pytest.mark.parametrize("version", VERSIONS)
def test_bouncing_ball_co_simulation_is_the_flights_between_bounces(version):
    r = co_simulation("BouncingBall", version, 3.0, 0.01, ["h", "v"])
    expected = np.array([ball(t) for t in r["time"]])
    errors = np.abs(np.column_stack([r["h"], r["v"]]) - expected)
    run_report.LINES.append(f"BouncingBall {version} CS vs closed-form flights: max |h| error {errors[:, 0].max():.1e} m, |v| {errors[:, 1].max():.1e} m/s")
    assert errors.max() < 1e-9


@pytest.mark.parametrize("version", VERSIONS)
def test_van_der_pol_co_simulation_agrees_with_scipy(version):
    r = co_simulation("VanDerPol", version, 20.0, 0.01, ["x0", "x1"])
    exact = solve_ivp(lambda t, x: [x[1], (1 - x[0] ** 2) * x[1] - x[0]], (0, 20), [2.0, 0.0], method="DOP853",
                      rtol=1e-13, atol=1e-13, t_eval=r["time"])
    error = np.max(np.abs(np.column_stack([r["x0"], r["x1"]]) - exact.y.T))
    run_report.LINES.append(f"VanDerPol {version} CS vs scipy DOP853 (rtol 1e-13): max abs error {error:.1e}")
    assert error < 1e-9


# Feedthrough through the whole range of every type: the extremes of each integer type (the
# 64-bit ones beyond 2^53, where a double would round), a Float32 that is not a double's
# rounding, a non-ASCII String and a Binary with NUL and 0xff bytes.
FMI3_VALUES = {
    "Float32": ("Float32_continuous_input", "Float32_continuous_output", [np.float32(1.1)]),
    "Float64": ("Float64_continuous_input", "Float64_continuous_output", [-1.25e-300]),
    "Int8": ("Int8_input", "Int8_output", [-128]),
    "UInt8": ("UInt8_input", "UInt8_output", [255]),
    "Int16": ("Int16_input", "Int16_output", [-32768]),
    "UInt16": ("UInt16_input", "UInt16_output", [65535]),
    "Int32": ("Int32_input", "Int32_output", [-2147483648]),
    "UInt32": ("UInt32_input", "UInt32_output", [4294967295]),
    "Int64": ("Int64_input", "Int64_output", [-(2 ** 63) + 1]),
    "UInt64": ("UInt64_input", "UInt64_output", [2 ** 64 - 1]),
    "Boolean": ("Boolean_input", "Boolean_output", [True]),
    "String": ("String_input", "String_output", ["Grüße, FMI!"]),
    "Binary": ("Binary_input", "Binary_output", [b"\x00\xff\x00 bytes"]),
}


def instantiate(version: str):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    path = fmu("Feedthrough", version)
    md = read_model_description(path)
    cls = FMU3Slave if version == "fmi3" else FMU2Slave
    slave = cls(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def test_feedthrough_fmi3_passes_every_type_through_exactly():
    slave, vr = instantiate("fmi3")
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    # The start values first: the outputs follow them before any input is set.
    assert slave.getString([vr["String_output"]]) == ["Set me!"]
    assert slave.getBinary([vr["Binary_output"]]) == [b"foo"]
    for ty, (i, o, value) in FMI3_VALUES.items():
        getattr(slave, f"set{ty}")([vr[i]], value)
    slave.doStep(0.0, 0.1)
    state = slave.getFMUState()
    for ty, (i, o, value) in FMI3_VALUES.items():
        got = getattr(slave, f"get{ty}")([vr[o]])
        assert list(got) == value, (ty, got, value)
    # An FMU state, serialized and restored after the inputs changed, brings every value back.
    blob = slave.serializeFMUState(state)
    slave.setInt64([vr["Int64_input"]], [7])
    slave.setString([vr["String_input"]], ["changed"])
    slave.setFMUState(slave.deserializeFMUState(blob))
    assert list(slave.getInt64([vr["Int64_output"]])) == FMI3_VALUES["Int64"][2]
    assert slave.getString([vr["String_output"]]) == ["Grüße, FMI!"]
    slave.freeFMUState(state)
    slave.terminate()
    slave.freeInstance()


def test_feedthrough_fmi2_passes_its_types_through_and_lists_only_them():
    slave, vr = instantiate("fmi2")
    # FMI 2.0 has no Float32, Int8..UInt64 or Binary: those variables are not in its description.
    assert "Int64_input" not in vr and "Binary_input" not in vr and "Float32_continuous_input" not in vr
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setReal([vr["Float64_continuous_input"]], [-1.25e-300])
    slave.setInteger([vr["Int32_input"]], [-2147483648])
    slave.setBoolean([vr["Boolean_input"]], [True])
    slave.setString([vr["String_input"]], ["Grüße, FMI!"])
    slave.doStep(0.0, 0.1)
    assert slave.getReal([vr["Float64_continuous_output"]]) == [-1.25e-300]
    assert slave.getInteger([vr["Int32_output"]]) == [-2147483648]
    assert slave.getBoolean([vr["Boolean_output"]]) == [True]
    assert slave.getString([vr["String_output"]]) == ["Grüße, FMI!".encode()]
    slave.terminate()
    slave.freeInstance()


def test_feedthrough_fmi3_arrays_pass_through_in_row_major_order():
    from fmpy.fmi1 import FMICallException
    slave, vr = instantiate("fmi3")
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setFloat64([vr["Float64_vector_input"]], [1.5, -2.0, 3e-10])
    slave.setInt32([vr["Int32_matrix_input"]], [1, 2, 3, -4])
    slave.doStep(0.0, 0.1)
    # An array's values come in order, and a scalar's after them in the same call.
    assert slave.getFloat64([vr["Float64_vector_output"], vr["Float64_continuous_output"]], nValues=4) == [1.5, -2.0, 3e-10, 0.0]
    assert slave.getInt32([vr["Int32_matrix_output"]], nValues=4) == [1, 2, 3, -4]
    # nValues must count the elements: an error, after which the instance can only be freed.
    with pytest.raises(FMICallException):
        slave.getFloat64([vr["Float64_vector_output"]], nValues=1)
    slave.freeInstance()
