"""Validates and simulates an FMU (FMI 2.0 or 3.0) with fmpy, for tests/export/fmu.rs.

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
v3 = md.fmiVersion.startswith("3")
# FMI 3.0 states the circuit's step; FMI 2.0 has no such attribute, so its default experiment's.
dt = float(md.coSimulation.fixedInternalStepSize if v3 else md.defaultExperiment.stepSize)
every = int(sys.argv[5]) if len(sys.argv) > 5 else 0
interval = every * dt if every > 0 else None
result = fmpy.simulate_fmu(fmu, stop_time=stop, start_values=starts, output_interval=interval)
with open(out, "w") as f:
    f.write(",".join(result.dtype.names) + "\n")
    for row in result:
        f.write(",".join(repr(float(x)) for x in row) + "\n")
# Low-level checks on one instance (fmpy's FMI 3.0 or 2.0 wrapper over the shared library).
from fmpy import extract  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402

unzipped = extract(fmu)
outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]


class Unit:
    """The calls of both versions under one spelling."""

    def __init__(self, name):
        cls = FMU3Slave if v3 else FMU2Slave
        self.s = cls(guid=md.guid, unzipDirectory=unzipped,
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate()

    def initialize(self, start_time=0.0):
        if v3:
            self.s.enterInitializationMode(startTime=start_time)
        else:
            self.s.setupExperiment(startTime=start_time)
            self.s.enterInitializationMode()

    def get(self, vrs):
        return self.s.getFloat64(vrs) if v3 else self.s.getReal(vrs)

    def get_state(self):
        return self.s.getFMUState() if v3 else self.s.getFMUstate()

    def set_state(self, state):
        return self.s.setFMUState(state) if v3 else self.s.setFMUstate(state)

    def free_state(self, state):
        return self.s.freeFMUState(state) if v3 else self.s.freeFMUstate(state)


unit = Unit("check")
unit.initialize()
during = unit.get(outputs)
unit.s.exitInitializationMode()
after = unit.get(outputs)
if during != after:
    print("outputs in initialization mode differ from those after it:", during, after)
    sys.exit(3)
state = unit.get_state()
for k in range(5):
    unit.s.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
first = unit.get(outputs)
unit.set_state(state)
for k in range(5):
    unit.s.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
again = unit.get(outputs)
unit.free_state(state)
if first != again:
    print("a restored FMU state does not replay:", first, again)
    sys.exit(4)
unit.s.terminate()
unit.s.freeInstance()
print("initialization-mode outputs and FMU state: ok")
other = Unit("late")
try:
    other.initialize(start_time=1.0)
except Exception as e:
    print("refused startTime 1:", e)
else:
    print("startTime 1 was accepted")
    sys.exit(5)
other.s.freeInstance()
try:
    fmpy.simulate_fmu(fmu, stop_time=10 * dt, output_interval=1.5 * dt)
except Exception as e:  # fmpy raises on the error status of doStep
    print("refused a step of 1.5 dt:", e)
else:
    print("a communication step of 1.5 dt was accepted")
    sys.exit(2)
