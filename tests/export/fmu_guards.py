"""Checks the guards of a Spinal FMU through fmpy's low-level FMI 3.0 wrapper, for
tests/export/fmu.rs (code review 2, R7-R9).

usage: fmu_guards.py FMU OTHER_FMU

FMU is tests/export's guard circuit: output `o` (limit -1..1) grows past its limit, node `c`
runs 2 inner steps of its own dt. OTHER_FMU has the same sizes and other equations. Prints one
line per check; exits non-zero at the first that fails."""
import struct
import sys

import fmpy
from fmpy import extract
from fmpy.fmi3 import FMU3Slave

path, other_path = sys.argv[1], sys.argv[2]


def slave(fmu, name):
    md = fmpy.read_model_description(fmu)
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    return md, s


def vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def refused(what, f):
    try:
        f()
    except Exception as e:  # fmpy raises on fmi3Error
        print(f"refused {what}: {e}")
        return True
    print(f"ACCEPTED {what}")
    sys.exit(1)


md, s = slave(path, "guards")
dt = float(md.coSimulation.fixedInternalStepSize)
s.enterInitializationMode()
s.exitInitializationMode()
# R8: the communication point must be the unit's time.
refused("a step from t = 123", lambda: s.doStep(currentCommunicationPoint=123.0, communicationStepSize=dt))
t = 0.0
for _ in range(40):
    s.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
    t += dt
o = s.getFloat64([vr(md, "o")])[0]
raw = s.getFloat64([vr(md, "raw")])[0]
if not (raw > 1.0 and o == 1.0):
    print(f"output not clamped to its limit: o = {o}, raw = {raw}")
    sys.exit(1)
print(f"output clamped: raw {raw} -> o {o}")
# R7: a node's step count is fixed: c.dt = dt (k would be 1) is refused, and nothing applied.
before = s.getFloat64([vr(md, "c.dt"), vr(md, "gain")])
refused("c.dt = dt", lambda: s.setFloat64([vr(md, "gain"), vr(md, "c.dt")], [5.0, dt]))
if s.getFloat64([vr(md, "c.dt"), vr(md, "gain")]) != before:
    print("a refused call applied some of its values")
    sys.exit(1)
print("a refused call applied none of its values")
refused("a call naming an output", lambda: s.setFloat64([vr(md, "gain"), vr(md, "o")], [5.0, 0.0]))
if s.getFloat64([vr(md, "gain")]) != before[1:]:
    print("a refused call applied some of its values")
    sys.exit(1)
# R9: serialised states are checked.
state = s.getFMUState()
good = s.serializeFMUState(state)
s.freeFMUState(state)
restored = s.deserializeFMUState(good)
s.setFMUState(restored)
s.freeFMUState(restored)
print("a serialised state of this unit is accepted")
bad_dt = bytearray(good)
bad_dt[8:16] = struct.pack("<d", float("-inf"))
refused("a state with dt = -inf", lambda: s.deserializeFMUState(bytes(bad_dt)))
s.terminate()
s.freeInstance()

md2, other = slave(other_path, "other")
other.enterInitializationMode()
other.exitInitializationMode()
st = other.getFMUState()
foreign = other.serializeFMUState(st)
other.freeFMUState(st)
if len(foreign) != len(good):
    print(f"the other model's state has another size ({len(foreign)} vs {len(good)})")
    sys.exit(1)
other.terminate()
other.freeInstance()
_, s = slave(path, "again")
refused("another model's state of the same size", lambda: s.deserializeFMUState(foreign))
# R7 at initialization: dt = 2 ms with c.dt = 0.5 ms would be 4 inner steps, not 2.
s.setFloat64([vr(md, "dt")], [2 * dt])
s.enterInitializationMode()
refused("dt = 2 ms with c.dt = 0.5 ms", lambda: s.exitInitializationMode())
s.freeInstance()
print("fmu guards: ok")
