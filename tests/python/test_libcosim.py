"""libcosim (libcosimpy 0.0.6, libcosim 0.11.2) as an independent importer.

* each FMU alone in libcosim: its variables as libcosim reads them, and values after one step;
* target/fmu/HelicopterLoop.ssp (written by the packager, build/src/ssp.rs): archive layout,
  the SSD as libcosim parses it, and the closed loop run by libcosim from the SSP;
* that run against experiment/libcosim_order.py, an fmpy master that calls the FMUs in
  libcosim's fixed-step order (step every unit, then transfer): they must agree to 1e-9; and the
  main job's order (set x, read q(u), step) must differ from it, so the comparison is sensitive
  to the one-step delay of the feedback under libcosim.
"""
from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType, CosimVariableVariability
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from experiment import cosim, coupling
from experiment.libcosim_order import SSP_CONTROLLER_PARAMETERS, run_libcosim_order

log_output_level(CosimLogLevel.WARNING)      # libcosim logs every FMI Library step otherwise

SSP_FILE = "HelicopterLoop.ssp"
STEP = 1e-3
STEP_NS = 1_000_000                          # libcosim's clock counts nanoseconds
TOL = 1e-9
HORIZONS = (0.005, 10.0)   # first steps (initialization order), 10 s; 50.0 passes too (+2-5 s)

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
LOOP = {("plant", x, "controller", x) for x in cosim.STATES} | \
       {("controller", u, "plant", u) for u in cosim.VOLTAGES}
CAUSALITY = {"input": CosimVariableCausality.INPUT, "parameter": CosimVariableCausality.PARAMETER,
             "output": CosimVariableCausality.OUTPUT,
             "calculatedParameter": CosimVariableCausality.CALCULATED_PARAMETER,
             "local": CosimVariableCausality.LOCAL}
VARIABILITY = {"fixed": CosimVariableVariability.FIXED, "tunable": CosimVariableVariability.TUNABLE,
               "discrete": CosimVariableVariability.DISCRETE,
               "continuous": CosimVariableVariability.CONTINUOUS}
TYPE = {"Real": CosimVariableType.REAL, "Boolean": CosimVariableType.BOOLEAN}


@pytest.fixture(scope="module")
def ssp(fmu_dir) -> str:
    path = os.path.join(fmu_dir, SSP_FILE)
    if not os.path.isfile(path):
        pytest.fail(f"{path} does not exist: build it with build/package.sh", pytrace=False)
    return path


def _variables(ex: CosimExecution, index: int) -> dict:
    return {v.name.decode(): v for v in ex.slave_variables(index)}


def _last(obs: CosimObserver, index: int, variables: dict, names) -> dict:
    return dict(zip(names, obs.last_real_values(index, [variables[n].reference for n in names])))


# --- the SSP archive --------------------------------------------------------------------------
def test_ssp_archive_holds_the_ssd_and_the_two_fmus(ssp, plant_fmu, ctrl_fmu):
    with zipfile.ZipFile(ssp) as z:
        assert set(z.namelist()) == {"SystemStructure.ssd", "resources/Helicopter2DOF.fmu",
                                     "resources/QuantizedAdaptiveController.fmu"}
        for member, fmu in (("resources/Helicopter2DOF.fmu", plant_fmu),
                            ("resources/QuantizedAdaptiveController.fmu", ctrl_fmu)):
            with open(fmu, "rb") as fh:
                assert z.read(member) == fh.read(), f"{member} is not {fmu}"
        ssd = z.read("SystemStructure.ssd")
    # libcosim's parser (boost::property_tree) matches the literal prefixes, not namespaces
    assert b"<ssd:SystemStructureDescription " in ssd
    root = ET.fromstring(ssd)
    assert root.tag == f"{{{NS['ssd']}}}SystemStructureDescription"
    assert root.get("version") == "1.0" and root.get("name")

    plant_md, ctrl_md = cosim.open_fmu(plant_fmu), cosim.open_fmu(ctrl_fmu)
    models = {"plant": plant_md, "controller": ctrl_md}
    components = {c.get("name"): c for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}
    assert set(components) == {"plant", "controller"}
    assert components["plant"].get("source") == "resources/Helicopter2DOF.fmu"
    assert components["controller"].get("source") == "resources/QuantizedAdaptiveController.fmu"

    # every connector agrees with the FMU's modelDescription (causality and type)
    for name, comp in components.items():
        for conn in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            v = models[name].variable(conn.get("name"))
            assert conn.get("kind") == v.causality, (name, v.name)
            assert conn.find(f"ssc:{v.type}", NS) is not None, (name, v.name)

    connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector"))
                   for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert connections == LOOP
    for a, x, b, y in connections:
        declared = {c.get("name") for c in components[a].iterfind("ssd:Connectors/ssd:Connector", NS)}
        assert x in declared and y in {c.get("name") for c in components[b].iterfind(
            "ssd:Connectors/ssd:Connector", NS)}

    assert components["plant"].find("ssd:ParameterBindings", NS) is None
    sets = components["controller"].findall(
        "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS)
    assert len(sets) == 1 and sets[0].get("version") == "1.0" and sets[0].get("name")
    bound = {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
             for p in sets[0].iterfind("ssv:Parameters/ssv:Parameter", NS)}
    assert bound == SSP_CONTROLLER_PARAMETERS          # what experiment/libcosim_order.py uses
    assert bound == {"c1": 6.0, "c2": 6.0, "c3": 3.0, "c4": 3.0,
                     "l1": 1.0, "l2": 1.0, "u10": 0.0, "u20": 0.0}
    for p in bound:
        assert ctrl_md.variable(p).causality == "parameter"

    exp = root.find("ssd:DefaultExperiment", NS)
    assert float(exp.get("startTime")) == 0.0 and float(exp.get("stopTime")) == 50.0
    algo = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(algo.get("baseStepSize")) == STEP


# --- each FMU alone ---------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fmu_alone_in_libcosim(which, plant_fmu, ctrl_fmu):
    path = plant_fmu if which == "plant" else ctrl_fmu
    md = cosim.open_fmu(path)
    ex = CosimExecution.from_step_size(STEP_NS)
    slave = CosimLocalSlave(fmu_path=path, instance_name=which)
    index = ex.add_local_slave(slave)
    assert index >= 0 and ex.num_slaves() == 1
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)

    variables = _variables(ex, index)
    assert set(variables) == set(md.names())
    for name, v in variables.items():
        d = md.variable(name)
        assert v.reference == d.valueReference, name
        assert CosimVariableType(v.type) == TYPE[d.type], name
        assert CosimVariableCausality(v.causality) == CAUSALITY[d.causality], name
        assert CosimVariableVariability(v.variability) == VARIABILITY[d.variability], name

    assert ex.step(1)
    assert ex.status().current_time == STEP_NS
    if which == "plant":
        # a calculated parameter (eq. 5) and a parameter, as fmpy reads them from the same FMU
        names = ["theta1_2", "theta1_3", "m"]
        with coupling.slave(path) as s:
            expected = s.get_values(names)
        got = _last(obs, index, variables, names)
        assert got == expected
        assert got["theta1_2"] == pytest.approx(1.8436, rel=1e-12)
        assert got["theta1_3"] == pytest.approx(0.0007, rel=1e-12)
    else:
        got = _last(obs, index, variables, ["pitch_ref", "c1", "l1"])
        assert got["pitch_ref"] == pytest.approx(
            math.radians(40) * math.sin(2 * math.pi * 0.05 * STEP), rel=1e-12)
        assert got["c1"] == 6.0 and got["l1"] == 0.0          # the FMU's defaults


# --- the closed loop from the SSP ---------------------------------------------------------------
def test_ssp_default_experiment_and_parameters(ssp):
    ex = CosimExecution.from_ssp_file(ssp)          # no step given: the SSD's fixed-step 1 ms
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.num_slaves() == 2
    assert ex.step(3)
    assert ex.status().current_time == 3 * STEP_NS
    ci = ex.slave_index_from_instance_name("controller")
    got = _last(obs, ci, _variables(ex, ci), list(SSP_CONTROLLER_PARAMETERS) + ["u1", "u2"])
    for p, value in SSP_CONTROLLER_PARAMETERS.items():
        assert got[p] == value, p
    assert got["u1"] == round(got["u1"]) and got["u2"] == round(got["u2"])   # l = 1 V levels
    assert (got["u1"], got["u2"]) != (0.0, 0.0)


PLANT_OBSERVED = ("pitch", "yaw")
CTRL_OBSERVED = ("u1", "u2", "z_track", "u_total", "pitch_ref")


def _run_libcosim(ssp: str, stop_time: float):
    n = int(round(stop_time / STEP))
    ex = CosimExecution.from_ssp_file(ssp, step_size=STEP_NS)
    last = CosimObserver.create_last_value()
    series = CosimObserver.create_time_series(buffer_size=n + 1)   # default keeps 10 000
    ex.add_observer(last)
    ex.add_observer(series)
    pi = ex.slave_index_from_instance_name("plant")
    ci = ex.slave_index_from_instance_name("controller")
    vp, vc = _variables(ex, pi), _variables(ex, ci)
    observed = [(pi, vp, n_) for n_ in PLANT_OBSERVED] + [(ci, vc, n_) for n_ in CTRL_OBSERVED]
    for index, variables, name in observed:
        assert series.start_time_series(index, variables[name].reference, CosimVariableType.REAL)
    assert ex.simulate_until(n * STEP_NS)
    assert ex.status().current_time == n * STEP_NS
    final = {**_last(last, pi, vp, PLANT_OBSERVED), **_last(last, ci, vc, CTRL_OBSERVED)}
    out = {}
    for index, variables, name in observed:
        # from step 1: libcosimpy 0.0.6 drops samples whose step number is 0 when it trims
        times, steps, values = series.time_series_real_samples(
            index, variables[name].reference, from_step=1, sample_count=n)
        assert list(steps) == list(range(1, n + 1)), name
        out[name] = np.array(values)
        out["time_ns"] = np.array(times)
    return final, out


@pytest.mark.parametrize("stop_time", HORIZONS)
def test_ssp_closed_loop_matches_libcosim_order(ssp, plant_fmu, ctrl_fmu, stop_time):
    final, series = _run_libcosim(ssp, stop_time)
    ref = run_libcosim_order(plant_fmu, ctrl_fmu, stop_time=stop_time, step=STEP,
                             outputs=PLANT_OBSERVED + CTRL_OBSERVED)
    n = int(round(stop_time / STEP))
    assert len(ref) == n + 1 and ref["time"][-1] == pytest.approx(stop_time, abs=1e-12)
    np.testing.assert_array_equal(series["time_ns"] / 1e9, ref["time"][1:])

    for name in ("pitch", "yaw", "z_track", "u_total"):
        assert abs(final[name] - ref[name][-1]) <= TOL, (name, final[name], ref[name][-1])
    for name in PLANT_OBSERVED + CTRL_OBSERVED:
        np.testing.assert_allclose(series[name], ref[name][1:], rtol=0, atol=TOL, err_msg=name)
    # quantized with l = 1 V: the voltages are whole volts, and not all zero
    for u in ("u1", "u2"):
        assert np.array_equal(series[u], np.round(series[u])) and np.any(series[u] != 0)
    assert final["z_track"] > 0 and final["u_total"] > 0

    # The main job's order (q(u(t_k)) from x(t_k) applied over [t_k, t_k+1]) is a different
    # loop: the comparison above must be able to tell them apart.
    main = cosim.run_closed_loop(plant_fmu, ctrl_fmu, stop_time=stop_time, step=STEP,
                                 l=(1.0, 1.0), params=SSP_CONTROLLER_PARAMETERS,
                                 outputs=("pitch", "yaw", "z_track", "u_total"))
    assert np.abs(main["pitch"][1:] - series["pitch"]).max() > 100 * TOL
    assert np.abs(main["yaw"][1:] - series["yaw"]).max() > 100 * TOL
    if stop_time >= 5:
        assert abs(main["u_total"][-1] - final["u_total"]) > 1e-3 * final["u_total"]
        # ... and both still follow the reference (within 0.5 deg once the transient is over)
        late = ref["time"][1:] >= 5.0
        err = np.abs(series["pitch"] - series["pitch_ref"])[late]
        assert np.degrees(err.max()) < 0.5
