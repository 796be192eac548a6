"""What fmpy 0.3.32 does with these FMUs on 64-bit ARM Linux, and the README's workaround, shown on
this x86-64 machine: fmpy decides its platform folders from `platform.machine()` when it is
imported, so a fresh interpreter that reports "aarch64" before importing fmpy takes the same
decisions an ARM machine would. Which library it then opens is seen from the path it loads
(the x86-64 one loads here; the aarch64 one cannot, and the error names its path). The ARM
library itself runs under qemu in tests/platforms/run.sh."""
import json
import os
import subprocess
import sys

# Run in a fresh interpreter that reports an ARM processor before fmpy is imported.
AS_ARM = """
import json, platform, sys
platform.machine = lambda: "aarch64"
import fmpy, fmpy.fmi1
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, workaround = sys.argv[1], sys.argv[2] == "1"
if workaround:
    fmpy.fmi1.platform = "aarch64-linux"    # the README's line
d = extract(fmu)
md = read_model_description(fmu)
try:
    slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
    loaded, error, path = True, "", slave.dll._name
except Exception as e:
    loaded, error, path = False, str(e), ""
print(json.dumps({"platform": fmpy.platform, "tuple": fmpy.platform_tuple,
                  "supported": sorted(fmpy.supported_platforms(fmu)), "loaded": loaded, "error": error, "path": path}))
"""


def _as_arm(fmu, workaround):
    # Absolute: fmpy changes into the library's directory to load it.
    out = subprocess.run([sys.executable, "-c", AS_ARM, os.path.abspath(fmu), "1" if workaround else "0"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_fmpy_on_arm_takes_the_x86_library_of_an_fmi2_fmu(plant_fmu):
    r = _as_arm(plant_fmu, workaround=False)
    # FMI 2.0: linux64 on any 64-bit Linux; FMI 3.0: the tuple, which is right.
    assert (r["platform"], r["tuple"]) == ("linux64", "aarch64-linux")
    # It knows no aarch64 folder, so it lists the FMU's x86 platforms only.
    assert r["supported"] == ["linux64", "win64"]
    # Here the x86-64 library loads: on ARM the same path fails to load (another ELF machine).
    assert r["loaded"], r["error"]
    assert os.path.join("binaries", "linux64", "Helicopter2DOF.so") in r["path"], r["path"]


def test_the_workaround_takes_the_aarch64_library(plant_fmu):
    r = _as_arm(plant_fmu, workaround=True)
    # An x86-64 process cannot load the ARM library: the error shows which file fmpy opened.
    assert not r["loaded"]
    assert os.path.join("binaries", "aarch64-linux", "Helicopter2DOF.so") in r["error"], r["error"]
