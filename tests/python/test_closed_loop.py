"""The two FMUs in closed loop through fmpy, paper scenario (Sec. IV), against the paper's
claims and against the independent reference_loop.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

import paper
import reference_loop
from experiment import cosim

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


def test_mu_is_constant_and_proportional_to_the_interval(sweep):
    """The output mu of eq. (45) with beta = beta_hat(0): a constant of each run, 0 without
    quantization and proportional to l (delta = l/2 by eq. (40) with u_k0 = 0), whichever way
    |beta_i| delta is read. Whether the FMU's number is the bound is
    test_theorem_2_ultimate_bound's question, answered from the states, not from a second
    transcription of the formula."""
    mu = {l: sweep[l]["mu"] for l in LEVELS}
    assert all(np.ptp(m) == 0.0 for m in mu.values())
    assert mu[0.0][0] == 0.0
    per_level = [mu[l][0] / l for l in LEVELS if l > 0]
    assert max(per_level) == pytest.approx(min(per_level), rel=1e-12), per_level


def z_norm_from_states(r) -> np.ndarray:
    """||z|| of eqs. (9)-(14) from the plant's outputs and the reference of Section IV, not
    from anything the controller reports."""
    t, a, w = r["time"], paper.PITCH_AMPLITUDE, 2 * math.pi * paper.PITCH_FREQUENCY
    c1, c2 = paper.C[:2]
    z1 = r["pitch"] - a * np.sin(w * t)
    z2 = r["yaw"]
    z3 = r["pitch_rate"] + c1 * z1 - a * w * np.cos(w * t)
    z4 = r["yaw_rate"] + c2 * z2
    return np.sqrt(z1 ** 2 + z2 ** 2 + z3 ** 2 + z4 ** 2)


@pytest.mark.parametrize("level", [0.1, 0.5, 1.0, 1.5])
def test_theorem_2_ultimate_bound(sweep, level):
    """Theorem 2: ||z|| converges to the set ||z|| <= mu (45), i.e. from some T on it stays
    inside. Measured T: 5.03 s (l = 0.1), 3.98 s, 2.82 s, 0.56 s (l = 1.5); asked: T <= 10 s,
    so the bound holds over the last 40 s at every communication point. For l = 1, Fig. 8: the
    norm enters the bound, leaves it for a short period, then remains within it.
    The bound is the FMU's own output mu, so that its reading of eq. (45) is held against the
    loop: after 10 s ||z|| reaches at most 0.63 mu, and at l = 1 it leaves the bound by up to
    1.2 mu, so a mu below 0.63 or above 1.2 times the right one fails here."""
    r = sweep[level]
    mu = r["mu"][0]
    outside = z_norm_from_states(r) > mu
    t_last_out = r["time"][outside].max()
    assert t_last_out <= 10.0, f"||z|| > mu = {mu:.4g} at t = {t_last_out} s"
    if level == 1.0:
        first_in = np.argmax(~outside)
        assert outside[first_in:].any(), "Fig. 8: ||z|| should leave the bound after entering"
        assert r["time"][first_in] < 1.0 and t_last_out < 5.0


def test_z_track_grows_with_quantization(sweep):
    """Table I: the tracking error (46) grows with the quantization interval."""
    z = [sweep[l]["z_track"][-1] for l in LEVELS]
    assert all(a < b for a, b in zip(z, z[1:])), z


@pytest.mark.parametrize("level", LEVELS)
def test_u_total_near_table_I(sweep, level):
    """Eq. (47) over 50 s within 5 % of Table I (the paper's are hardware measurements)."""
    measured = paper.TABLE_I[level][1]
    u_total = sweep[level]["u_total"][-1]
    assert abs(u_total - measured) / measured < 0.05, (u_total, measured)


@pytest.mark.parametrize("level", [0.0, 1.0])
def test_fmus_match_reference_loop(sweep, reference, level):
    """Same sampled-data loop, other implementation of the integrator (the reference's RK4 at
    1 ms, the FMU's RK4 with substeps from its error estimate; measured with the FMU's earlier
    Dormand-Prince: within 2e-11 relative in z_track and 6e-13 rad in the state), so
    a 1e-8 tolerance still sees a change of the loop far below anything the paper reports."""
    r, ref = sweep[level], reference[level]
    assert r["z_track"][-1] == pytest.approx(ref["z_track"], rel=1e-8)
    assert r["u_total"][-1] == pytest.approx(ref["u_total"], rel=1e-8)
    final = np.array([r[s][-1] for s in cosim.STATES])
    assert np.abs(final - ref["final_state"]).max() < 1e-9, (final, ref["final_state"])


FLIPPED_BETA2 = {"beta2_hat0_1": 0.0645,          # +b21 where eq. (23) puts -b21
                 "beta2_hat_min_1": 0.00645, "beta2_hat_max_1": 0.645}   # the box, mirrored


def test_sign_convention_of_eq_23(plant_fmu, ctrl_fmu):
    """beta_hat_2 = [-beta_hat_21, beta_hat_22] (eq. 23) matters. The FMU started with the
    first element's sign flipped (its box mirrored with it, else the start value is refused)
    inverts the wrong B_hat (eq. 19) and loses the yaw: measured 2.2 deg within 5 s, 0.47 deg
    still after 10 s (the projection holds the estimates on their box, so it does not diverge),
    where the paper's sign keeps |yaw| below 0.01 deg (test_no_quantization_tracks). The
    reference loop started with the same flipped estimate gives the same trajectory."""
    out = ("yaw", "pitch", "pitch_ref")
    wrong = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=STOP, step=H,
                                  params=FLIPPED_BETA2, outputs=out, record_every=10)
    yaw = np.degrees(np.abs(wrong["yaw"]))
    late = wrong["time"] >= 10.0
    assert yaw.max() > 1.5, yaw.max()
    assert yaw[late].max() > 0.2, yaw[late].max()
    # pitch is still tracked: the wrong sign shows in the yaw
    assert np.degrees(np.abs(wrong["pitch"] - wrong["pitch_ref"])[late]).max() < 0.05

    ref = reference_loop.simulate(reference_loop.Scenario(beta2_0=(0.0645, 0.0810)), t_end=STOP,
                                  h=H, record_every=10)
    ref_yaw = np.array([row[2] for row in ref["rows"]])
    assert np.abs(wrong["yaw"] - ref_yaw).max() < 1e-6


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
