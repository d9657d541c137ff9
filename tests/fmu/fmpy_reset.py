"""Runs an exported FMU twice through FMPy's low-level API, with fmiReset between:
python fmpy_reset.py FMU OUTPUT STEPS STEP. Prints the two runs' final OUTPUT values; exits 1
when they differ (reset must bring the instance back to its state after instantiation)."""
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

fmu, output, steps, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
unzipdir = extract(fmu)
v2 = md.fmiVersion.startswith("2")
cls = FMU2Slave if v2 else FMU3Slave
token = md.guid if v2 else md.instantiationToken
slave = cls(guid=token, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
slave.instantiate()


def run():
    if v2:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([vr["road"]], [0.02])
        slave.exitInitializationMode()
    else:
        slave.enterInitializationMode(startTime=0.0)
        slave.setFloat64([vr["road"]], [0.02])
        slave.exitInitializationMode()
    t = 0.0
    for _ in range(steps):
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    get = slave.getReal if v2 else slave.getFloat64
    return get([vr[output]])[0]


first = run()
slave.reset()
second = run()
slave.terminate()
slave.freeInstance()
shutil.rmtree(unzipdir, ignore_errors=True)
print(repr(first), repr(second))
sys.exit(0 if first == second else 1)
