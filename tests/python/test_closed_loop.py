"""The two FMUs in closed loop through fmpy, paper scenario (Sec. IV), against the paper's
claims and against the independent reference_loop.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

import reference_loop
from experiment import cosim
from experiment.run import PAPER_TABLE_I

LEVELS = [0.0, 0.1, 0.5, 1.0, 1.5]
STOP, H = 50.0, 1e-3
OUTPUTS = cosim.DEFAULT_OUTPUTS + ("z1", "z2", "z3", "z4", "pitch_ref_d1")


@pytest.fixture(scope="module")
def sweep(plant_fmu, ctrl_fmu):
    """The full Table I sweep, once per session, every communication point recorded."""
    return cosim.run_sweep(plant_fmu, ctrl_fmu, LEVELS, workers=2, stop_time=STOP, step=H,
                           outputs=OUTPUTS)


@pytest.fixture(scope="module")
def reference():
    return {l: reference_loop.simulate(reference_loop.Scenario(l=(l, l)), t_end=STOP, h=H,
                                       record_every=1000)
            for l in (0.0, 1.0)}


def internal_reference(ctrl_fmu):
    """The controller's own sine references from its parameters, as the six
    EXTERNAL_REFERENCE values (x_r, x_r', x_r'' for pitch, then yaw; Assumption 1)."""
    fmu = cosim.open_fmu(ctrl_fmu)
    waves = []
    for axis in ("pitch", "yaw"):
        a, f, o = (fmu.start(f"{axis}_ref_{p}") for p in ("amplitude", "frequency", "offset"))
        if fmu.variable(f"{axis}_ref_amplitude").unit == "deg":
            a, o = math.radians(a), math.radians(o)
        waves.append((a, 2 * math.pi * f, o))

    def r(t):
        out = []
        for a, w, o in waves:
            s, c = math.sin(w * t), math.cos(w * t)
            out += [o + a * s, a * w * c, -a * w * w * s]
        return out
    return r


def test_scenario_is_the_papers(sweep, ctrl_fmu):
    """Defaults of the controller FMU: 40 deg sin(2 pi 0.05 t) pitch, zero yaw (Sec. IV)."""
    r = sweep[0.0]
    w = 2 * math.pi * 0.05
    assert np.abs(r["pitch_ref"] - math.radians(40) * np.sin(w * r["time"])).max() < 1e-12
    assert np.abs(r["pitch_ref_d1"] - math.radians(40) * w * np.cos(w * r["time"])).max() < 1e-12
    assert np.abs(r["yaw_ref"]).max() == 0.0
    fmu = cosim.open_fmu(ctrl_fmu)
    assert [fmu.start(n) for n in ("c1", "c2", "c3", "c4", "lambda")] == [6, 6, 3, 3, 0.999]


def test_no_quantization_tracks(sweep):
    """Theorem 1 / Fig. 5: tracking errors vanish (the loop is started with exact estimates)."""
    r = sweep[0.0]
    late = r["time"] >= 10.0
    pitch_err = np.degrees(np.abs(r["pitch"] - r["pitch_ref"])[late]).max()
    yaw_err = np.degrees(np.abs(r["yaw"])[late]).max()
    assert pitch_err < 0.05, pitch_err
    assert yaw_err < 0.01, yaw_err
    assert np.array_equal(r["u1"], r["u1_unquantized"])         # l = 0: q(u) = u, eq. (8)


def test_error_coordinates(sweep):
    """z of eqs. (9)-(14) and its norm as reported by the controller."""
    r = sweep[1.0]
    assert np.abs(r["z1"] - (r["pitch"] - r["pitch_ref"])).max() < 1e-12          # (9)
    assert np.abs(r["z2"] - (r["yaw"] - r["yaw_ref"])).max() < 1e-12              # (10)
    z3 = r["pitch_rate"] + 6 * r["z1"] - r["pitch_ref_d1"]                        # (11), (13)
    assert np.abs(r["z3"] - z3).max() < 1e-12
    assert np.abs(r["z4"] - (r["yaw_rate"] + 6 * r["z2"])).max() < 1e-12          # (12), (14)
    zn = np.sqrt(r["z1"] ** 2 + r["z2"] ** 2 + r["z3"] ** 2 + r["z4"] ** 2)
    assert np.abs(r["z_norm"] - zn).max() < 1e-12


def test_quantizer_levels(sweep):
    """Eq. (8) with u_k0 = 0, l = 1: q(u) is an integer voltage within l/2 of u."""
    r = sweep[1.0]
    for k in (1, 2):
        q, u = r[f"u{k}"], r[f"u{k}_unquantized"]
        assert np.array_equal(q, np.round(q))
        assert np.abs(q - u).max() <= 0.5 + 1e-12                                 # (40)
        assert len(np.unique(q)) > 3


def test_quantized_error_bound(sweep):
    """Theorem 2 / Fig. 8: ||z|| <= mu once the transient is over (t >= 5 s)."""
    r = sweep[1.0]
    mu = r["mu"]
    assert np.ptp(mu) == 0.0
    # eq. (45) with beta = beta_hat(0), delta_k = l/2 (eq. 40), lambda = 0.999, c0 = 3
    assert mu[0] == pytest.approx(reference_loop.mu_bound(reference_loop.Scenario(l=(1, 1))),
                                  rel=1e-12)
    late = r["time"] >= 5.0
    worst = (r["z_norm"][late] / mu[late]).max()
    assert worst <= 1.0, f"max ||z||/mu for t >= 5 s is {worst}"


def test_z_track_grows_with_quantization(sweep):
    """Table I: the tracking error (46) grows with the quantization interval."""
    z = [sweep[l]["z_track"][-1] for l in LEVELS]
    assert all(a < b for a, b in zip(z, z[1:])), z


@pytest.mark.parametrize("level", LEVELS)
def test_u_total_near_table_I(sweep, level):
    """Eq. (47) over 50 s within 5 % of Table I (the paper's are hardware measurements)."""
    paper = PAPER_TABLE_I[level][1]
    u_total = sweep[level]["u_total"][-1]
    assert abs(u_total - paper) / paper < 0.05, (u_total, paper)


@pytest.mark.parametrize("level", [0.0, 1.0])
def test_fmus_match_reference_loop(sweep, reference, level):
    r, ref = sweep[level], reference[level]
    assert r["z_track"][-1] == pytest.approx(ref["z_track"], rel=1e-3)
    assert r["u_total"][-1] == pytest.approx(ref["u_total"], rel=1e-3)
    final = np.array([r[s][-1] for s in cosim.STATES])
    assert np.abs(final - ref["final_state"]).max() < 1e-6, (final, ref["final_state"])


def test_sign_convention_of_eq_23(sweep):
    """beta_hat_2 = [-beta_hat_21, beta_hat_22] (eq. 23) matters: read with the opposite sign
    the inverse of B_hat (eq. 19) pushes the yaw the wrong way and the loop is unstable -- the
    reference diverges past 5 deg of yaw within 0.25 s (measured 8.6 deg; it overflows soon
    after) -- while the FMU loop keeps |yaw| below 0.01 deg over all 50 s."""
    wrong = reference_loop.simulate(reference_loop.Scenario(flip_beta2_sign=True), t_end=0.25)
    assert max(abs(math.degrees(row[2])) for row in wrong["rows"]) > 5.0
    assert np.degrees(np.abs(sweep[0.0]["yaw"])).max() < 0.01


def test_external_reference_equals_internal(plant_fmu, ctrl_fmu):
    """external_reference = true, fed with the controller's own sine, gives the same loop."""
    kw = dict(stop_time=10.0, step=H, l=(1.0, 1.0), outputs=OUTPUTS)
    internal = cosim.run_closed_loop(plant_fmu, ctrl_fmu, **kw)
    external = cosim.run_closed_loop(plant_fmu, ctrl_fmu, reference=internal_reference(ctrl_fmu),
                                     **kw)
    for name in OUTPUTS:
        assert np.abs(internal[name] - external[name]).max() <= 1e-9 * (
            1 + np.abs(internal[name]).max()), name


def test_external_reference_is_followed(plant_fmu, ctrl_fmu):
    """A different external yaw reference (10 deg sine, 0.1 Hz) is tracked: the inputs are used."""
    a, w = math.radians(10), 2 * math.pi * 0.1
    pitch = internal_reference(ctrl_fmu)

    def r(t):
        return pitch(t)[:3] + [a * math.sin(w * t), a * w * math.cos(w * t),
                               -a * w * w * math.sin(w * t)]
    res = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=20.0, step=H, reference=r,
                                outputs=("yaw", "yaw_ref"))
    late = res["time"] >= 10.0
    assert np.abs(res["yaw_ref"] - a * np.sin(w * res["time"])).max() < 1e-12
    assert np.degrees(np.abs(res["yaw"] - res["yaw_ref"])[late]).max() < 0.05
    assert np.degrees(np.abs(res["yaw"])).max() > 9.0
