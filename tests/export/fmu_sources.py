"""Builds an FMU from its sources/ as an importer on another platform would, for
tests/export/fmu.rs: checks both FMI checkers pass, removes the shipped binary, has fmpy build
the platform binary from sources/ (CMake from PyPI, every warning on), and simulates the
shipped and the rebuilt unit side by side.

usage: fmu_sources.py FMU STOP_TIME START_VALUES_JSON

Prints the checkers' verdicts, the build's warnings and whether every output of every
communication point is identical bit for bit; exits non-zero at the first failure."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile

import fmpy
import numpy as np
from fmpy.build import build_platform_binary
from fmpy.util import create_zip_archive
from fmpy.validation import validate_fmu

fmu, stop, starts = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3])
bin_dir = os.path.dirname(sys.executable)
# fmpy runs `cmake`; the virtual environment's (PyPI's cmake) is on no PATH by itself.
os.environ["PATH"] = bin_dir + os.pathsep + os.environ.get("PATH", "")

problems = validate_fmu(fmu)
if problems:
    print("fmpy validation problems:", *problems, sep="\n  ")
    sys.exit(1)
check = subprocess.run([os.path.join(bin_dir, "fmutool"), "-input", fmu, "-check"],
                       capture_output=True, text=True)
said = check.stdout + check.stderr
if check.returncode != 0 or "seems to be compliant" not in said or "No semantic error" not in said:
    print(f"fmutool -check failed (exit {check.returncode}):\n{said}")
    sys.exit(1)
print("fmutool -check: compliant, no semantic error")

work = tempfile.mkdtemp(prefix="spinal-fmu-sources-")
try:
    unzipped = os.path.join(work, "unit")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    md = fmpy.read_model_description(unzipped)
    shutil.rmtree(os.path.join(unzipped, "binaries"))
    os.mkdir(os.path.join(work, "build"))
    log = os.path.join(work, "build.log")
    with open(log, "w") as out:
        old_out, old_err = os.dup(1), os.dup(2)
        os.dup2(out.fileno(), 1)
        os.dup2(out.fileno(), 2)
        try:
            build_platform_binary(unzipped, build_dir=os.path.join(work, "build"),
                                  all_warnings=True)
            ok = True
        except Exception as e:  # noqa: BLE001 - reported below with the build's output
            ok = e
        finally:
            os.dup2(old_out, 1)
            os.dup2(old_err, 2)
    text = open(log).read()
    if ok is not True:
        print(f"building from sources/ failed: {ok}\n{text}")
        sys.exit(1)
    warnings = [line for line in text.splitlines() if "warning:" in line]
    print(f"built from sources/ with {len(warnings)} compiler warnings")
    for w in warnings:
        print("  ", w)
    rebuilt = os.path.join(work, "rebuilt.fmu")
    create_zip_archive(rebuilt, unzipped)
    v3 = md.fmiVersion.startswith("3")
    dt = float(md.coSimulation.fixedInternalStepSize if v3 else md.defaultExperiment.stepSize)
    a = fmpy.simulate_fmu(fmu, stop_time=stop, start_values=starts, output_interval=dt)
    b = fmpy.simulate_fmu(rebuilt, stop_time=stop, start_values=starts, output_interval=dt)
    same = len(a) == len(b) and all(np.array_equal(a[n], b[n]) for n in a.dtype.names)
    print(f"shipped and rebuilt: {len(a)} rows, identical bit for bit: {same}")
    if not same:
        sys.exit(1)
finally:
    shutil.rmtree(work, ignore_errors=True)
