#!/usr/bin/env python3
"""A property test of the command line against hostile input.

A seeded generator makes --cases command lines: a small scene with one to three of its keys (every key of the
scene format, and every parameter of every model and integrator `forcelab list` prints) set to extreme,
non-finite, wrong-typed or nonsensical values, with a random choice of every option of run, resume, sweep,
stability, list and check and of the global ones. For each: forcelab must exit 0, 2 or 3 (128 + a signal, a
crash, is a failure); on 2 it prints exactly one line; on 0 every value in every CSV it wrote and every float
of every VTK frame is finite; and no run takes more than --limit seconds. The first failure is printed with
its command line; exits non-zero.
"""
import argparse
import csv
import math
import os
import random
import re
import shutil
import struct
import subprocess
import sys

SCENE = """[simulation]
model = "sph"
dt = 0.0005
steps = 2
[domain]
min = [0, 0, 0]
max = [0.05, 0.05, 0.05]
[walls]
enabled = true
[[block]]
min = [0, 0, 0]
count = [6, 6, 6]
spacing = 0.0036535
jitter = 0.1
[[box]]
min = [0.03, 0.03, 0]
max = [0.04, 0.04, 0.01]
spacing = 0.0025
[[probe]]
at = [0.011, 0.011, 0.011]
"""
KEYS = ["simulation.model", "simulation.integrator", "simulation.dt", "simulation.dt_safety", "simulation.steps",
        "simulation.time", "domain.min", "domain.max", "domain.gravity", "walls.enabled", "walls.stiffness",
        "walls.damping", "walls.particles", "grid.skin", "block.0.min", "block.0.max", "block.0.count",
        "block.0.spacing", "block.0.velocity", "block.0.jitter", "block.1.spacing", "block", "simulation",
        "nonsense.key", "sph", "simulation.dt.x", "block.0.kind", "box.0.min", "box.0.max", "box.0.spacing",
        "box.0.hollow", "box.0.open", "box.0.layers", "box", "probe.0.at", "probe.0.kind", "probe.0.floor",
        "probe.0.name", "probe", "domain.periodic", "kinds.boundary_mass", "kinds"]
NUMBERS = ["0", "-1", "1", "0.5", "2", "1e-300", "1e300", "1e39", "-1e-39", "3.0e-45", "nan", "inf", "-inf", "-0.0",
           "0.001", "1e-7"]
OTHERS = ["true", "false", '"x"', '""', '"auto"', '"sph"', '"spring_mass"', '"a\\nb"', "[]", "[1]", "[0,0,0]",
          "[nan,0,0]", "[1e300,1e300,1e300]", "[-1,-1,-1]", '[1,"a",2]', "[[1],[2],[3]]", "[0.01,0.01,0.01]",
          "[6,6,6]", "[0,6,6]", "[1,1,1]", "[2000,2000,500]", "{a=1}", "[[", "=", "2147483648",
          "9223372036854775807", "-9223372036854775808"]
# Values that keep a run short: steps and counts stay small (a run of a million steps is long, not wrong).
BOUNDED = {"simulation.steps": ["-1", "0", "1", "3", "1.5", '"x"', "true", "[1]", "nan"],
           "block.0.count": ["[6,6,6]", "[0,6,6]", "[1,1,1]", "[-1,2,2]", "[2000,2000,500]", "[6,6]", "[6.5,6,6]",
                             "[2147483647,2,2]", '"x"'],
           "block.0.spacing": ["0", "-1", "1e-300", "1e300", "nan", "0.001", "0.01", '"x"', "[1]"],
           "simulation.time": ["0", "-1", "1e-300", "nan", "inf", "0.0001", '"x"'],
           "simulation.dt": ["0", "-1", "1e-300", "1e300", "nan", "inf", "0.0001", '"auto"', '"soon"', "[1]"]}
INIT = {"nan.csv": "x,y,z\n0,0,0\nnan,0,0\n", "empty.csv": "", "header.csv": "x,y,z\n", "one.csv": "x,y,z\n0.01,0.01,0.01\n",
        "big.csv": "x,y,z,vx,vy,vz\n1e30,0,0,0,0,0\n0,0,0,1e30,0,0\n", "short.csv": "x,y,z\n0,0\n",
        "huge.csv": "x,y,z\n1e39,0,0\n", "good.csv": "x,y,z,vx,vy,vz\n0.01,0.01,0.01,0,0,0\n0.012,0.01,0.01,0,0,0\n"}


def fail(message):
    sys.exit(f"property_check: {message}")


def parameters(forcelab):
    """model.param and integrator.param for every parameter forcelab list prints."""
    out = subprocess.run([forcelab, "list"], capture_output=True, text=True, check=True).stdout
    keys, owner = [], None
    for line in out.splitlines():
        if m := re.match(r"(model|integrator) (\S+): ", line):
            owner = m.group(2)
        elif owner and (m := re.match(r"  (\w+)\s+default ", line)):
            keys.append(f"{owner}.{m.group(1)}")
    return keys


def finite_csv(path):
    with open(path, newline="") as f:
        for row in csv.reader(f):
            for cell in row:
                try:
                    v = float(cell)
                except ValueError:
                    continue
                if not math.isfinite(v):
                    return f"{path}: non-finite {cell}"
    return None


def finite_vtp(path):
    with open(path, "rb") as f:
        data = f.read()
    marker = data.find(b'<AppendedData encoding="raw">')
    if marker < 0:
        return f"{path}: no appended data"
    start = data.index(b"_", marker) + 1
    for m in re.finditer(rb'type="Float32" Name="(\w+)" NumberOfComponents="\d+" format="appended" offset="(\d+)"',
                         data[:marker]):
        at = start + int(m.group(2))
        (size,) = struct.unpack_from("<Q", data, at)
        for (v,) in struct.iter_unpack("<f", data[at + 8:at + 8 + size]):
            if not math.isfinite(v):
                return f"{path}: non-finite {m.group(1).decode()}"
    return None


# Plausible values of each kind, so that half the keys set keep the scene runnable and the runs' outputs
# get checked.
SANE = {"array": ["[0,0,0]", "[0,0,-9.81]", "[0.06,0.06,0.06]", "[0.001,0.001,0.001]", "[0.3,0,0]"],
        "bool": ["true", "false"], "string": ['"sph"', '"spring_mass"', '"leapfrog"', '"rk4"', '"auto"'],
        "count": ["[6,6,6]", "[4,5,6]", "[10,10,10]"],
        "kind": ['"fluid"', '"boundary"'], "faces": ['["z+"]', "[]", '["x-","y+"]'],
        "probe": ['"point"', '"height"'], "point": ["[0.011,0.011,0.011]", "[0.02,0.02]", "[0.049,0,0.05]"],
        "axes": ["true", "false", "[true,false,false]", "[false,true,true]", "[true,true]", "[1,0,0]"],
        "number": ["1", "0.5", "0.1", "0.001", "10", "1000", "1e6", "0.0001"]}
KINDS = {"domain.min": "array", "domain.max": "array", "domain.gravity": "array", "block.0.min": "array",
         "block.0.max": "array", "block.0.velocity": "array", "walls.enabled": "axes", "walls.particles": "bool",
         "simulation.model": "string", "simulation.integrator": "string", "block.0.count": "count",
         "block.0.kind": "kind", "box.0.min": "array", "box.0.max": "array", "box.0.hollow": "bool",
         "box.0.open": "faces", "probe.0.kind": "probe", "probe.0.at": "point", "domain.periodic": "axes"}


def value_for(rng, key):
    if rng.random() < 0.5:
        return rng.choice(SANE[KINDS.get(key, "number")])
    if key in BOUNDED:
        return rng.choice(BOUNDED[key])
    return rng.choice(NUMBERS + OTHERS)


def command(rng, work, keys, scene, checkpoint):
    """One hostile command line and the output files it may write."""
    outputs = {}
    sets = [f"{k}={value_for(rng, k)}" for k in rng.sample(keys, rng.randint(0, 3))]
    pre = []
    if rng.random() < 0.15:
        pre += ["--simd", rng.choice(["scalar", "sse4", "avx2", "avx512", "neon", "x"])]
    if rng.random() < 0.05:
        pre += ["--plugin", rng.choice([os.path.join(work, "none.so"), scene])]
    kind = rng.choices(["run", "resume", "sweep", "stability", "list", "check", "other"],
                       [70, 10, 5, 2, 3, 3, 7])[0]
    if kind == "other":
        return pre + rng.choice([[], ["--version"], ["frobnicate"], ["run"], ["--steps", "3"], ["run", scene, "--bogus"],
                                 ["run", "/nonexistent.toml"], ["resume"], ["check", "nope"]]), outputs
    if kind == "list":
        return pre + ["list"], outputs
    if kind == "check":
        return pre + ["check", rng.choice(["sph", "spring_mass", "sphh", ""])], outputs
    if kind == "sweep":
        args = ["sweep", "--own", "--case", rng.choice(["oscillator", "spring_pair", "nope"]), "--out",
                os.path.join(work, "sweep.csv"), "--scenes", rng.choice([os.path.join(work, "nodir"), SCENES])]
        for s in sets[:1]:
            args += ["--set", s]
        for option, values in (("--model", ["spring_mass", "sph", "x"]), ("--threads", ["1", "2", "0"]),
                               ("--full", None), ("--curves", [os.path.join(work, "curves.csv")])):
            if rng.random() < 0.3:
                args += [option] + ([rng.choice(values)] if values else [])
        outputs["csv"] = [os.path.join(work, "sweep.csv"), os.path.join(work, "curves.csv")]
        return pre + args, outputs
    if kind == "stability":
        return pre + ["stability", "--model", rng.choice(["spring_mass", "x"]), "--integrator",
                      rng.choice(["leapfrog", "rk5"]), "--stiffness", rng.choice(["0", "-1", "nan", "7"]),
                      "--out", os.path.join(work, "stab"), "--scenes", SCENES] + rng.choice(
                          [[], ["--own"], ["--threads", "1"], ["--threads", "x"]]), outputs
    if kind == "resume":
        args = ["resume", rng.choice([checkpoint, scene, os.path.join(work, "none.ckpt")])]
    else:
        args = ["run", scene] + [w for s in sets for w in ("--set", s)]
        if rng.random() < 0.3:
            args += ["--model", rng.choice(["sph", "spring_mass", "sphx", ""])]
        if rng.random() < 0.3:
            args += ["--integrator", rng.choice(["leapfrog", "rk4", "symplectic_euler", "explicit_euler", "rk5"])]
        if rng.random() < 0.2:
            args += ["--dt", rng.choice(BOUNDED["simulation.dt"])]
        if rng.random() < 0.15:
            args += ["--init", os.path.join(work, rng.choice(list(INIT)))]
    if rng.random() < 0.3:
        args += ["--steps", rng.choice(BOUNDED["simulation.steps"])]
    if rng.random() < 0.3:
        args += ["--threads", rng.choice(["1", "2", "3", "0", "-1", "x"])]
    for option, name in (("--dump", "dump.csv"), ("--diagnostics", "diag.csv"), ("--timing", "timing.csv"),
                         ("--probes", "probes.csv")):
        if rng.random() < 0.4:
            path = os.path.join(work, name)
            args += [option, path]
            outputs.setdefault("csv", []).append(path)
    if rng.random() < 0.2:
        args += ["--vtk", os.path.join(work, "frames"), "--every", rng.choice(["1", "2", "0", "-3", "x"])]
        outputs["vtk"] = os.path.join(work, "frames")
    if rng.random() < 0.3:
        args += ["--checkpoint", os.path.join(work, "out.ckpt")]
        if rng.random() < 0.5:
            args += ["--checkpoint-every", rng.choice(["1", "0", "-1", "x"])]
    if kind == "resume" and rng.random() < 0.3:
        args += ["--allow-different-build"]
    return pre + args, outputs


SCENES = ""


def main():
    global SCENES
    ap = argparse.ArgumentParser()
    ap.add_argument("--forcelab", required=True)
    ap.add_argument("--scenes", required=True, help="the validation scenes' folder")
    ap.add_argument("--work", required=True, help="scratch folder (emptied first)")
    ap.add_argument("--cases", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--limit", type=float, default=20.0, help="seconds a run may take")
    a = ap.parse_args()
    SCENES = a.scenes
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    scene = os.path.join(a.work, "scene.toml")
    with open(scene, "w") as f:
        f.write(SCENE)
    for name, text in INIT.items():
        with open(os.path.join(a.work, name), "w") as f:
            f.write(text)
    checkpoint = os.path.join(a.work, "good.ckpt")
    subprocess.run([a.forcelab, "run", scene, "--checkpoint", checkpoint], check=True, stdout=subprocess.DEVNULL)
    keys = KEYS + parameters(a.forcelab)
    # Thread teams that wait passively, as make test's (CMakePresets.json): spinning teams of two processes on
    # two cores slow each other a hundredfold (`check sph` 0.2 s alone, over 20 s beside another test), which
    # the time limit would take for a hang.
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    rng = random.Random(a.seed)
    codes = {}
    for k in range(a.cases):
        args, outputs = command(rng, a.work, keys, scene, checkpoint)
        for f in outputs.get("csv", []):
            if os.path.exists(f):
                os.remove(f)
        shutil.rmtree(outputs.get("vtk", os.path.join(a.work, "frames")), ignore_errors=True)
        line = "forcelab " + " ".join(f"'{w}'" if " " in w or not w else w for w in args)
        try:
            done = subprocess.run([a.forcelab] + args, capture_output=True, text=True, timeout=a.limit, env=env)
        except subprocess.TimeoutExpired:
            fail(f"case {k}: ran past {a.limit} s: {line}")
        codes[done.returncode] = codes.get(done.returncode, 0) + 1
        if done.returncode not in (0, 2, 3):
            fail(f"case {k}: exit {done.returncode}: {line}\n{done.stderr[-2000:]}")
        usage = done.stderr.startswith("forcelab: compare particle force models")  # no subcommand: the help
        if done.returncode == 2 and done.stderr.count("\n") != 1 and not usage:
            fail(f"case {k}: exit 2 with {done.stderr.count(chr(10))} lines: {line}\n{done.stderr[-2000:]}")
        if done.returncode == 0:
            for f in outputs.get("csv", []):
                if os.path.exists(f) and (problem := finite_csv(f)):
                    fail(f"case {k}: {problem}: {line}")
            folder = outputs.get("vtk")
            if folder and os.path.isdir(folder):
                for name in os.listdir(folder):
                    if name.endswith(".vtp") and (problem := finite_vtp(os.path.join(folder, name))):
                        fail(f"case {k}: {problem}: {line}")
    print(f"property_check: {a.cases} cases, exit codes {dict(sorted(codes.items()))}")


if __name__ == "__main__":
    main()
