"""Validates and simulates an FMU with fmpy, for tests/export/fmu.rs.

usage: fmpy_check.py FMU STOP_TIME START_VALUES_JSON OUT_CSV [STEPS_PER_OUTPUT]

Prints fmpy's validation problems (exit 1 if there are any), simulates from 0 to STOP_TIME with
the given start values and an output (communication) interval of STEPS_PER_OUTPUT circuit
steps (default: fmpy's choice, the FMU's step doubled until at most 1000 points), and writes the result
as CSV with every float in round-trip notation. Then checks that a communication step that is
not a multiple of the circuit's dt is refused (exit 2 if it is accepted)."""
import json
import sys

import fmpy
from fmpy.validation import validate_fmu

fmu, stop, starts, out = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3]), sys.argv[4]
problems = validate_fmu(fmu)
if problems:
    print("validation problems:", *problems, sep="\n  ")
    sys.exit(1)
md = fmpy.read_model_description(fmu)
dt = float(md.coSimulation.fixedInternalStepSize)
every = int(sys.argv[5]) if len(sys.argv) > 5 else 0
interval = every * dt if every > 0 else None
result = fmpy.simulate_fmu(fmu, stop_time=stop, start_values=starts, output_interval=interval)
with open(out, "w") as f:
    f.write(",".join(result.dtype.names) + "\n")
    for row in result:
        f.write(",".join(repr(float(x)) for x in row) + "\n")
# Low-level checks on one instance (fmpy's FMI 3.0 wrapper over the shared library).
from fmpy import extract  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402

unzipped = extract(fmu)
outputs = [v for v in md.modelVariables if v.causality == "output"]
slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="check")
slave.instantiate()
slave.enterInitializationMode()
during = slave.getFloat64([v.valueReference for v in outputs])
slave.exitInitializationMode()
after = slave.getFloat64([v.valueReference for v in outputs])
if during != after:
    print("outputs in initialization mode differ from those after it:", during, after)
    sys.exit(3)
state = slave.getFMUState()
for k in range(5):
    slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
first = slave.getFloat64([v.valueReference for v in outputs])
slave.setFMUState(state)
for k in range(5):
    slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
again = slave.getFloat64([v.valueReference for v in outputs])
slave.freeFMUState(state)
if first != again:
    print("a restored FMU state does not replay:", first, again)
    sys.exit(4)
slave.terminate()
slave.freeInstance()
print("initialization-mode outputs and FMU state: ok")
other = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="late")
other.instantiate()
try:
    other.enterInitializationMode(startTime=1.0)
except Exception as e:
    print("refused startTime 1:", e)
else:
    print("startTime 1 was accepted")
    sys.exit(5)
other.freeInstance()
try:
    fmpy.simulate_fmu(fmu, stop_time=10 * dt, output_interval=1.5 * dt)
except Exception as e:  # fmpy raises on the fmi3Error of doStep
    print("refused a step of 1.5 dt:", e)
else:
    print("a communication step of 1.5 dt was accepted")
    sys.exit(2)
