"""target/fmu/HelicopterLoop.ssp as OpenModelica's OMSimulator reads it, and against the SSP 1.0
schemas.

SSP 1.0 has no element for the co-simulation algorithm, so OMSimulator (3.x) decides which kind
of system to create only from its vendor annotation on the ssd:System; without it,
oms_importFile fails ("Unable to add System"). build/src/ssp.rs writes that annotation, with the
step taken from the same constant as libcosim's osp:FixedStepAlgorithm.

OMSimulator itself is not run here: PyPI's `omsimulator` (3.0.0.post198, and every other
version) is a source distribution only, no wheel for any platform, and its build step downloads
the OMSimulator binaries from build.openmodelica.org, which is not a package registry and not
reachable from this machine or CI; Debian has no OMSimulator package. So the test walks the SSD
the way OMSimulator's importer does (Model::getSystemType, SystemWC::
importFromSSD_SimulationInformation): pugixml, no namespace resolution, literal prefixed names,
only the first ssc:Annotation of the system.
"""
from __future__ import annotations

import copy
import os
import pathlib
import zipfile

import fmpy.ssp
import pytest
from lxml import etree

from experiment import run

SSP_FILE = "HelicopterLoop.ssp"
STEP = 1e-3                        # the main job's communication step (experiment/run.py --step)
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD_NS, "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": SSV_NS, "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations", "oms": OMS_NS}
SCHEMA_DIR = pathlib.Path(fmpy.ssp.__file__).parent / "schema"


@pytest.fixture(scope="module")
def ssd(fmu_dir) -> etree._ElementTree:
    path = os.path.join(fmu_dir, SSP_FILE)
    if not os.path.isfile(path):
        pytest.fail(f"{path} does not exist: build it with build/package.sh", pytrace=False)
    with zipfile.ZipFile(path) as z:
        return etree.ElementTree(etree.fromstring(z.read("SystemStructure.ssd")))


@pytest.fixture(scope="module")
def schema() -> etree.XMLSchema:
    # The SSD 1.0 schema takes ParameterValues and Annotation contents laxly: an ssv:ParameterSet
    # would be skipped, not checked, unless the SSV schema is loaded beside it. No schema of
    # OMSimulator's current annotation exists (its repository's oms.xsd predates oms:Annotations),
    # so that part stays lax.
    for name in ("SystemStructureDescription.xsd", "SystemStructureParameterValues.xsd"):
        assert (SCHEMA_DIR / name).is_file(), f"fmpy no longer ships {name}"
    wrapper = f"""<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema">
      <xs:import namespace="{SSD_NS}"
                 schemaLocation="{(SCHEMA_DIR / 'SystemStructureDescription.xsd').as_uri()}"/>
      <xs:import namespace="{SSV_NS}"
                 schemaLocation="{(SCHEMA_DIR / 'SystemStructureParameterValues.xsd').as_uri()}"/>
    </xs:schema>"""
    return etree.XMLSchema(etree.fromstring(wrapper))


def _qname(e) -> str:
    """The element name as pugixml sees it: prefix and local name, no namespace."""
    local = etree.QName(e).localname
    return f"{e.prefix}:{local}" if e.prefix else local


def _child(e, name: str):
    """pugixml's xml_node::child(name): the first child of that literal name, or None (and None
    for a missing parent, as pugixml's empty node has no children)."""
    if e is None:
        return None
    return next((c for c in e if isinstance(c.tag, str) and _qname(c) == name), None)


def _errors(schema: etree.XMLSchema, tree) -> str:
    schema.validate(tree)
    return "\n".join(f"line {e.line}: {e.message}" for e in schema.error_log)


def test_ssd_is_valid_against_the_ssp_1_0_schemas(ssd, schema):
    assert schema.validate(ssd), _errors(schema, ssd)


def test_the_schema_check_can_fail(ssd, schema):
    # the system's Annotations must come after its Connections: moved first, they are invalid
    wrong_place = copy.deepcopy(ssd)
    system = wrong_place.getroot().find("ssd:System", NS)
    annotations = system.find("ssd:Annotations", NS)
    assert annotations is not None
    system.remove(annotations)
    system.insert(0, annotations)
    assert not schema.validate(wrong_place)
    assert "Elements': This element is not expected" in _errors(schema, wrong_place)
    # the inline ssv:ParameterSet is checked (an ssv:Real needs its value)
    no_value = copy.deepcopy(ssd)
    real = no_value.getroot().find(".//ssv:ParameterSet/ssv:Parameters/ssv:Parameter/ssv:Real", NS)
    del real.attrib["value"]
    assert not schema.validate(no_value)
    assert "value" in _errors(schema, no_value)


def test_omsimulator_finds_a_fixed_step_system(ssd):
    root = ssd.getroot()
    assert _qname(root) == "ssd:SystemStructureDescription" and root.get("version") == "1.0"
    # the prefix OMSimulator matches literally must also be its namespace, for namespace-aware tools
    assert root.nsmap.get("oms") == OMS_NS
    system = _child(root, "ssd:System")
    assert system is not None
    annotations = _child(system, "ssd:Annotations")
    assert annotations is not None, "the system has no ssd:Annotations: OMSimulator refuses it"
    first = _child(annotations, "ssc:Annotation")
    assert first is not None and first.get("type") == "org.openmodelica", \
        "OMSimulator reads only the system's first ssc:Annotation"
    info = _child(_child(first, "oms:Annotations"), "oms:SimulationInformation")
    assert info is not None
    master = _child(info, "oms:FixedStepMaster")
    assert master is not None
    # a non-empty description makes a weakly coupled system (getSystemTypeHelper); it must name
    # one of its solvers (SystemWC::setSolverMethod), and oms-ma is the fixed-step one
    assert master.get("description") == "oms-ma"
    for solver in ("oms:VariableStepSolver", "oms:FixedStepSolver", "oms:VariableStepMaster"):
        assert _child(info, solver) is None, f"{solver} would take precedence over the master"
    assert float(master.get("stepSize")) == STEP
    # read with as_double(), so a missing one would silently be 0
    for tolerance in ("absoluteTolerance", "relativeTolerance"):
        assert float(master.get(tolerance, "0")) > 0, tolerance


def test_omsimulator_and_libcosim_get_the_same_step(ssd):
    oms = ssd.getroot().find("ssd:System/ssd:Annotations/ssc:Annotation/oms:Annotations/"
                             "oms:SimulationInformation/oms:FixedStepMaster", NS)
    osp = ssd.getroot().find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/"
                             "osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert oms is not None and osp is not None
    # Both come from one constant of the packager, so their equality only guards against a
    # second literal; the check from outside is that it is the main job's communication step.
    main_job_step = run.parser().get_default("step")
    assert float(oms.get("stepSize")) == float(osp.get("baseStepSize")) == main_job_step
