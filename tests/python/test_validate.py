"""fmpy.validation.validate_fmu (schema, ModelStructure, start values, causality/variability,
units) and the interface contract the master relies on, for the FMI 2.0 FMUs (target/fmu) and
the FMI 3.0 FMUs (target/fmu/fmi3) alike."""
import os
import zipfile

import fmpy
from fmpy.validation import validate_fmu
import pytest

from experiment import cosim

# The data acquisition FMU: not part of the main job's two-FMU loop, so not among cosim's
# files, but validated like the other two.
DAQ_FILE = "AeroDAQ.fmu"
LOOP_NAMES = [cosim.PLANT_FILE, cosim.CONTROLLER_FILE]
NAMES = LOOP_NAMES + [DAQ_FILE]

# Per FMI version: the subfolder of fmu_dir, fmiVersion, and the platform folders of the three
# binaries (FMI 3.0 §2.5.1.1 names them by platform tuple; FMI 2.0.4 §2.3 names x86's linux64
# and win64, and has other platforms use FMI 3.0's tuples: aarch64-linux in both).
VERSIONS = {
    "fmi2": ("", "2.0", {"linux64": "so", "win64": "dll", "aarch64-linux": "so"}),
    "fmi3": ("fmi3", "3.0", {"x86_64-linux": "so", "x86_64-windows": "dll", "aarch64-linux": "so"}),
}


def _path(fmu_dir, version, name):
    path = os.path.join(fmu_dir, VERSIONS[version][0], name)
    if not os.path.isfile(path):
        pytest.fail(f"{path} does not exist: build the FMUs with build/package.sh", pytrace=False)
    return path


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", NAMES)
def test_validate_fmu(fmu_dir, version, name):
    problems = validate_fmu(_path(fmu_dir, version, name))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", NAMES)
def test_version_interfaces_and_platforms(fmu_dir, version, name):
    path = _path(fmu_dir, version, name)
    _, fmi_version, platforms = VERSIONS[version]
    info = fmpy.read_model_description(path)
    assert info.fmiVersion == fmi_version
    assert info.coSimulation is not None and info.modelExchange is not None
    # What `fmpy info` lists as the platforms: it maps x86_64-linux to linux64 and
    # x86_64-windows to win64, and knows no aarch64 folder, so the ARM library is not listed.
    # The DLL is run under wine and the ARM library under qemu by tests/platforms/run.sh.
    assert sorted(fmpy.supported_platforms(path)) == ["linux64", "win64"]
    # ... and the folders are the version's own, one library each, named by modelIdentifier.
    model_identifier = info.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as z:
        binaries = {n for n in z.namelist() if n.startswith("binaries/")}
    assert binaries == {f"binaries/{p}/{model_identifier}.{ext}" for p, ext in platforms.items()}


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_fmus_hold_the_fmi2_libraries(fmu_dir, name):
    """One library exports both fmi2* and fmi3*: the FMI 3.0 FMU ships the same three files."""
    files = {}
    for version in VERSIONS:
        with zipfile.ZipFile(_path(fmu_dir, version, name)) as z:
            files[version] = [z.read(n) for n in sorted(z.namelist()) if n.startswith("binaries/")]
            assert z.read("documentation/index.html")
    # Sorted: aarch64-linux < linux64 < win64 and aarch64-linux < x86_64-linux < x86_64-windows:
    # the same order of platforms in both.
    assert files["fmi2"] == files["fmi3"]


@pytest.mark.parametrize("ssp_name, names", [("HelicopterLoop.ssp", LOOP_NAMES), ("HelicopterLoopDAQ.ssp", NAMES)])
def test_each_version_has_its_loop_ssp(fmu_dir, ssp_name, names):
    """HelicopterLoop.ssp (plant, controller) and HelicopterLoopDAQ.ssp (plant, AeroDAQ,
    controller) of each version: the same SSD, the version's FMU files inside, nothing else."""
    ssd = {}
    for version in VERSIONS:
        ssp = _path(fmu_dir, version, ssp_name)
        with zipfile.ZipFile(ssp) as z:
            ssd[version] = z.read("SystemStructure.ssd")
            assert sorted(z.namelist()) == sorted(["SystemStructure.ssd"] + [f"resources/{n}" for n in names])
            for name in names:
                with open(_path(fmu_dir, version, name), "rb") as f:
                    assert z.read(f"resources/{name}") == f.read(), f"{ssp}: resources/{name}"
    assert ssd["fmi2"] == ssd["fmi3"]


def test_fmi3_time_clock_and_event_indicators(fmu_dir):
    """What FMI 3.0 adds to the tables: the independent time, the sample clocks of the
    controller and AeroDAQ (interval from sample_period, queried with fmi3GetIntervalDecimal),
    the controller's event indicators."""
    for name in NAMES:
        info = fmpy.read_model_description(_path(fmu_dir, "fmi3", name))
        variables = {v.name: v for v in info.modelVariables}
        assert [v.name for v in info.modelVariables if v.causality == "independent"] == ["time"]
        assert variables["time"].variability == "continuous"
        clocks = [v for v in info.modelVariables if v.type == "Clock"]
        if name in (cosim.CONTROLLER_FILE, DAQ_FILE):
            assert info.numberOfEventIndicators == (2 if name == cosim.CONTROLLER_FILE else 0)
            [clock] = clocks
            assert (clock.causality, clock.variability, clock.intervalVariability) == ("input", "discrete", "fixed")
            assert clock.intervalDecimal is None
            assert not [v.name for v in info.modelVariables if v.clocks]
        else:
            assert info.numberOfEventIndicators == 0 and clocks == []
        fmi2 = fmpy.read_model_description(_path(fmu_dir, "fmi2", name))
        assert info.numberOfContinuousStates == fmi2.numberOfContinuousStates
        # The same names, units, display units, descriptions and start values as FMI 2.0.
        for v in fmi2.modelVariables:
            w = variables[v.name]
            assert (w.causality, w.variability, w.initial, w.unit, w.displayUnit, w.description, w.start) \
                == (v.causality, v.variability, v.initial, v.unit, v.displayUnit, v.description, v.start), v.name
            assert w.type == {"Real": "Float64", "Boolean": "Boolean"}[v.type]


def test_interface_names(plant_fmu, ctrl_fmu):
    """The fixed contract between the FMUs and this master (names, causality)."""
    plant, ctrl = cosim.open_fmu(plant_fmu), cosim.open_fmu(ctrl_fmu)
    assert set(plant.names("input")) == set(cosim.VOLTAGES)
    assert set(cosim.STATES) <= set(plant.names("output"))
    assert set(cosim.STATES) | set(cosim.EXTERNAL_REFERENCE) <= set(ctrl.names("input"))
    assert set(cosim.DEFAULT_OUTPUTS) - set(cosim.STATES) <= set(ctrl.names("output"))
    for s in cosim.STATES:       # x(0) is given through these start values
        assert plant.variable(s).initial == "exact"
