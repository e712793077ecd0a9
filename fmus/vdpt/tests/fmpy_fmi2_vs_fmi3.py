#!/usr/bin/env python3
"""The packaged FMI 2.0 and FMI 3.0 VD&PT FMUs through FMPy (the real binaries, the real loader):
validate_fmu on every FMU, then UDDS through the 2.0 and the 3.0 sedan FMU side by side with the
harness's cycle driver (a = dv_ref/dt (central difference over +-10 ms) + 1.0 1/s * (v_ref - v),
10 ms step, each FMU on its own closed loop), and a pedal schedule through the two SUV FMUs;
every output after every step must be bit-identical. Exit status 1 on any difference.

    scripts/package-fmu && .venv/bin/python fmus/vdpt/tests/fmpy_fmi2_vs_fmi3.py
"""

import bisect
import csv
import shutil
import struct
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[3]
FMU_DIR = ROOT / "target" / "fmu"
OUTPUTS = ["vehicle_speed", "vehicle_accel", "distance", "fuel_rate", "fuel_mass",
           "engine_speed", "engine_torque", "brake_force"]
H_S = 0.01
SPEED_GAIN_PER_S = 1.0


def bits(x):
    return struct.pack("<d", x)


class Trace:
    """v_ref(t) with linear interpolation, as vdpt::cycle::SpeedTrace."""

    def __init__(self, path):
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f)]
        self.t = [float(r["time_s"]) for r in rows]
        self.v = [float(r["speed_mps"]) for r in rows]

    def speed(self, t):
        ts, vs = self.t, self.v
        if t <= ts[0]:
            return vs[0]
        if t >= ts[-1]:
            return vs[-1]
        k = bisect.bisect_right(ts, t)
        w = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
        return vs[k - 1] + w * (vs[k] - vs[k - 1])

    def accel(self, t, h):
        return (self.speed(t + h) - self.speed(t - h)) / (2.0 * h)


class Fmu:
    """One instance of a packaged FMU (2.0 or 3.0) with name-based access."""

    def __init__(self, path, start_time):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        kw = dict(guid=self.md.guid, unzipDirectory=self.dir, instanceName=path.stem,
                  modelIdentifier=self.md.coSimulation.modelIdentifier)
        self.v3 = self.md.fmiVersion.startswith("3")
        self.fmu = FMU3Slave(**kw) if self.v3 else FMU2Slave(**kw)
        self.fmu.instantiate()
        if self.v3:
            self.fmu.enterInitializationMode(startTime=start_time)
        else:
            self.fmu.setupExperiment(startTime=start_time)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.out_vrs = [self.vr[n] for n in OUTPUTS]

    def set(self, names, values):
        vrs = [self.vr[n] for n in names]
        if self.v3:
            self.fmu.setFloat64(vrs, values)
        else:
            self.fmu.setReal(vrs, values)

    def outputs(self):
        if self.v3:
            reals = self.fmu.getFloat64(self.out_vrs)
            gear = self.fmu.getInt32([self.vr["gear"]])[0]
        else:
            reals = self.fmu.getReal(self.out_vrs)
            gear = self.fmu.getInteger([self.vr["gear"]])[0]
        return list(reals) + [gear]

    def step(self, t, h):
        r = self.fmu.doStep(t, h)
        if self.v3:
            event, terminate, early, last = r
            assert not (event or terminate or early), r
            return last
        return None

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def side_by_side(fmu2_path, fmu3_path, start_time, steps, inputs, h_of):
    a, b = Fmu(fmu2_path, start_time), Fmu(fmu3_path, start_time)
    assert sorted(a.vr.items()) == sorted((n, r) for n, r in b.vr.items() if n != "time"), \
        "same variable names and value references"
    ya, yb = a.outputs(), b.outputs()
    assert [bits(x) for x in ya] == [bits(x) for x in yb], "initial outputs"
    t = start_time
    for k in range(steps):
        names, ua = inputs(k, t, ya)
        _, ub = inputs(k, t, yb)
        assert [bits(x) for x in ua] == [bits(x) for x in ub], f"inputs at step {k}"
        a.set(names, ua)
        b.set(names, ub)
        h = h_of(k)
        a.step(t, h)
        last = b.step(t, h)
        t += h
        ya, yb = a.outputs(), b.outputs()
        if [bits(x) for x in ya] != [bits(x) for x in yb]:
            diff = [(n, x, y) for n, x, y in zip(OUTPUTS + ["gear"], ya, yb) if bits(x) != bits(y)]
            raise AssertionError(f"outputs differ after step {k} (t = {t}): {diff}")
        assert abs(last - t) < 1e-9, (last, t)
    a.close()
    b.close()
    return dict(zip(OUTPUTS + ["gear"], ya))


def main():
    problems = 0
    for name in ["vdpt.fmu", "vdpt_suv.fmu", "vdpt_fmi3.fmu", "vdpt_suv_fmi3.fmu"]:
        p = validate_fmu(str(FMU_DIR / name))
        print(f"validate_fmu {name}: {p if p else 'no problems'}")
        problems += len(p)
    if problems:
        return 1

    trace = Trace(ROOT / "data" / "cycles" / "udds.csv")
    t0 = trace.t[0]
    n = round((trace.t[-1] - t0) / H_S)
    iv = OUTPUTS.index("vehicle_speed")

    def driver(k, _t, y):
        t = t0 + k * H_S
        a = trace.accel(t, H_S) + SPEED_GAIN_PER_S * (trace.speed(t) - y[iv])
        return ["accel_demand"], [a]

    o = side_by_side(FMU_DIR / "vdpt.fmu", FMU_DIR / "vdpt_fmi3.fmu", t0, n, driver, lambda k: H_S)
    print(f"UDDS sedan, {n} steps of {H_S} s: all outputs bit-identical (2.0 vs 3.0); "
          f"fuel {o['fuel_mass']:.1f} g over {o['distance']:.1f} m")

    def pedals(k, _t, _y):
        phase = (k // 600) % 3
        acc = 0.2 + 0.1 * ((k % 600) / 600.0) if phase == 0 else 0.0
        brk = 0.15 if phase == 2 else 0.0
        return ["accelerator_pedal", "brake_pedal"], [acc, brk]

    steps = [0.01, 0.0137, 0.005]
    o = side_by_side(FMU_DIR / "vdpt_suv.fmu", FMU_DIR / "vdpt_suv_fmi3.fmu", 0.0, 5000,
                     pedals, lambda k: steps[k % 3])
    print(f"SUV pedal schedule, 5000 uneven steps: all outputs bit-identical (2.0 vs 3.0); "
          f"fuel {o['fuel_mass']:.1f} g over {o['distance']:.1f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
