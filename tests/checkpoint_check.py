#!/usr/bin/env python3
"""Checkpoints and interrupts of forcelab run, end to end.

1. Resume: for both models and every integrator, a run of 2N steps against N steps with --checkpoint and
   forcelab resume --steps N: the same dump, byte for byte, and the same diagnostics rows after step N. The
   halves run on other thread counts (1, then 2) and the resumed half on every SIMD target this CPU runs.
2. Hostile checkpoints: truncated, corrupted, another format version, another build (exit 2, one line);
   another build with --allow-different-build resumes.
3. Kill: forcelab run --checkpoint-every 1 killed with SIGKILL at random moments, many times: every
   checkpoint left loads and resumes, and (for a few) to the same dump as a run straight to its step.
4. Interrupts: SIGINT and SIGTERM finish the step, write the checkpoint, the dump and the diagnostics, and
   exit 130 and 143 with one line saying where the run stopped; the files are whole and the checkpoint
   resumes.
Exits non-zero with a message on the first failure.
"""
import argparse
import os
import random
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
import zlib

MAGIC = b"forcelab checkpoint\n"


def fail(message):
    sys.exit(f"checkpoint_check: {message}")


class Runner:
    def __init__(self, forcelab, scene, work):
        self.forcelab, self.scene, self.work = forcelab, scene, work

    def path(self, name):
        return os.path.join(self.work, name)

    def run(self, args, expect=0, timeout=120):
        done = subprocess.run([self.forcelab] + args, capture_output=True, text=True, timeout=timeout)
        if expect is not None and done.returncode != expect:
            fail(f"forcelab {' '.join(args)}: exit {done.returncode}, expected {expect}: {done.stderr.strip()}")
        return done


def read(path):
    with open(path, "rb") as f:
        return f.read()


def rows_after(path, step):
    """The diagnostics rows after `step` (the header dropped)."""
    with open(path) as f:
        lines = f.read().splitlines()
    return [l for l in lines[1:] if int(l.split(",")[0]) > step]


def simd_targets(r):
    out = r.run(["--version"]).stdout
    m = re.search(r"simd targets this CPU runs: (.*)", out)
    return [t.strip() for t in m.group(1).split(",")] if m else []


def check_resume(r):
    n = 12
    targets = simd_targets(r)
    if not targets:
        fail("forcelab --version names no SIMD target")
    for model in ("sph", "spring_mass"):
        for integrator in ("explicit_euler", "symplectic_euler", "leapfrog", "rk4"):
            common = [r.scene, "--model", model, "--integrator", integrator, "--dt", "0.0001"]
            whole, whole_diag = r.path("whole.csv"), r.path("whole_diag.csv")
            r.run(["run"] + common + ["--steps", str(2 * n), "--threads", "2", "--dump", whole,
                                      "--diagnostics", whole_diag])
            ckpt = r.path("half.ckpt")
            r.run(["run"] + common + ["--steps", str(n), "--threads", "1", "--checkpoint", ckpt,
                                      "--diagnostics", r.path("first_diag.csv")])
            # Every target for leapfrog, the default; the first (the CPU's best) for the others.
            for target in targets if integrator == "leapfrog" else targets[:1]:
                what = f"{model} {integrator} resumed on {target}"
                dump, diag = r.path("resumed.csv"), r.path("resumed_diag.csv")
                r.run(["--simd", target, "resume", ckpt, "--steps", str(n), "--threads", "2", "--dump", dump,
                       "--diagnostics", diag])
                if read(dump) != read(whole):
                    fail(f"{what}: the dump differs from the uninterrupted run's")
                if rows_after(diag, n) != rows_after(whole_diag, n) or len(rows_after(diag, n)) != n:
                    fail(f"{what}: the diagnostics rows after step {n} differ from the uninterrupted run's")
            if rows_after(r.path("first_diag.csv"), -1) != [l for l in rows_after(whole_diag, -1)
                                                          if int(l.split(",")[0]) <= n]:
                fail(f"{model} {integrator}: the first half's diagnostics differ from the uninterrupted run's")
    print(f"resume: same dump and diagnostics for 2 models x 4 integrators; leapfrog on {', '.join(targets)}")


# A channel periodic along x with walls across y and z: the grid's wrap, saved and loaded with its cells.
PERIODIC = """[simulation]
model = "sph"
dt = 0.0002
steps = 24
[domain]
min = [0, 0, 0]
max = [0.0365, 0.022, 0.03]
periodic = [true, false, false]
[[block]]
min = [0, 0, 0]
count = [10, 6, 6]
spacing = 0.00365
jitter = 0.1
velocity = [0.5, 0, 0]
"""


def check_resume_periodic(r):
    scene = r.path("periodic.toml")
    with open(scene, "w") as f:
        f.write(PERIODIC)
    for model in ("sph", "spring_mass"):
        for integrator in ("leapfrog", "rk4"):
            common = [scene, "--model", model, "--integrator", integrator]
            whole, dump, ckpt = r.path("p_whole.csv"), r.path("p_resumed.csv"), r.path("p_half.ckpt")
            r.run(["run"] + common + ["--steps", "24", "--threads", "2", "--dump", whole])
            r.run(["run"] + common + ["--steps", "12", "--threads", "1", "--checkpoint", ckpt])
            r.run(["resume", ckpt, "--steps", "12", "--threads", "2", "--dump", dump])
            if read(dump) != read(whole):
                fail(f"periodic {model} {integrator}: the resumed dump differs from the uninterrupted run's")
    print("resume, periodic along x: same dump for 2 models x 2 integrators")


def rewrite(data, payload):
    """A checkpoint holding `payload`, with a correct size and checksum."""
    head = data[:len(MAGIC) + 4]
    return head + struct.pack("<Q", len(payload)) + payload + struct.pack("<I", zlib.crc32(payload))


def check_hostile(r):
    ckpt = r.path("good.ckpt")
    r.run(["run", r.scene, "--steps", "3", "--checkpoint", ckpt])
    data = read(ckpt)
    head = len(MAGIC) + 4 + 8
    (size,) = struct.unpack("<Q", data[len(MAGIC) + 4:head])
    payload = data[head:head + size]
    (length,) = struct.unpack("<Q", payload[:8])
    build = payload[8:8 + length]
    other_build = payload[:8] + bytes([build[0] ^ 1]) + build[1:] + payload[8 + length:]
    cases = {
        "empty": (b"", "not a forcelab checkpoint"),
        "other file": (b"id,x,y,z\n0,1,2,3\n", "not a forcelab checkpoint"),
        "truncated head": (data[:len(MAGIC) + 6], "truncated"),
        "truncated": (data[:len(data) // 2], "truncated"),
        "one byte short": (data[:-1], "truncated"),
        "one byte long": (data + b"\0", "past its end"),
        "corrupted": (data[:head + size // 2] + bytes([data[head + size // 2] ^ 0x40]) + data[head + size // 2 + 1:],
                      "checksum"),
        "format 2": (MAGIC + struct.pack("<I", 2) + data[len(MAGIC) + 4:], "format 2"),
        "other build": (rewrite(data, other_build), "--allow-different-build"),
        "state cut short": (rewrite(data, payload[:-16]), "ends early"),
    }
    for name, (content, fragment) in cases.items():
        bad = r.path("bad.ckpt")
        with open(bad, "wb") as f:
            f.write(content)
        done = r.run(["resume", bad, "--steps", "1"], expect=2)
        if done.stderr.count("\n") != 1 or fragment not in done.stderr:
            fail(f"{name} checkpoint: expected one line with '{fragment}', got {done.stderr!r}")
    with open(r.path("bad.ckpt"), "wb") as f:
        f.write(rewrite(data, other_build))
    r.run(["resume", r.path("bad.ckpt"), "--steps", "1", "--allow-different-build"])
    print(f"hostile: {len(cases)} bad checkpoints refused with one line; another build's resumes when allowed")


def started_at(r, ckpt):
    """The step a checkpoint holds, from forcelab resume --steps 0."""
    out = r.run(["resume", ckpt, "--steps", "0"]).stdout
    m = re.search(r"resumed at step (\d+)", out)
    if not m:
        fail(f"forcelab resume printed no 'resumed at step': {out!r}")
    return int(m.group(1))


def check_kill(r, kills, seed):
    rng = random.Random(seed)
    ckpt = r.path("kill.ckpt")
    compared = resumed = 0
    for k in range(kills):
        for f in (ckpt, ckpt + ".tmp"):
            if os.path.exists(f):
                os.remove(f)
        p = subprocess.Popen([r.forcelab, "run", r.scene, "--model", ["sph", "spring_mass"][k % 2], "--steps",
                              "100000", "--checkpoint", ckpt, "--checkpoint-every", "1"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.15, 0.6))
        p.send_signal(signal.SIGKILL)
        p.wait()
        if not os.path.exists(ckpt):
            continue  # killed before the first checkpoint
        step = started_at(r, ckpt)
        resumed += 1
        dump = r.path("kill_resumed.csv")
        r.run(["resume", ckpt, "--steps", "2", "--dump", dump])
        if k < 4:  # the resumed steps against a run straight to that step
            straight = r.path("kill_straight.csv")
            r.run(["run", r.scene, "--model", ["sph", "spring_mass"][k % 2], "--steps", str(step + 2), "--dump",
                   straight])
            if read(straight) != read(dump):
                fail(f"kill {k}: resumed from step {step}, the dump differs from a run straight to step {step + 2}")
            compared += 1
    if resumed < kills // 2:
        fail(f"kill: only {resumed} of {kills} runs had written a checkpoint when killed: too early to test")
    print(f"kill: {kills} SIGKILLs, all {resumed} checkpoints left resumed; {compared} compared bitwise")


def check_signals(r):
    for sig, code, name in ((signal.SIGINT, 130, "SIGINT"), (signal.SIGTERM, 143, "SIGTERM")):
        ckpt, dump, diag = r.path("sig.ckpt"), r.path("sig_dump.csv"), r.path("sig_diag.csv")
        if os.path.exists(diag):
            os.remove(diag)
        p = subprocess.Popen([r.forcelab, "run", r.scene, "--steps", "1000000", "--checkpoint", ckpt, "--dump", dump,
                              "--diagnostics", diag], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        # Signal it once it is stepping (its handlers are set before the first step; a row after step 1).
        for _ in range(400):
            if os.path.exists(diag) and open(diag).read().count("\n") >= 3:
                break
            time.sleep(0.05)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        m = re.search(rf"stopped by {name} after step (\d+)", err)
        if p.returncode != code or err.count("\n") != 1 or not m:
            fail(f"{name}: exit {p.returncode} (expected {code}), stderr {err!r}")
        step = int(m.group(1))
        with open(diag) as f:
            lines = f.read().splitlines()
        if len(lines) != step + 2 or int(lines[-1].split(",")[0]) != step:
            fail(f"{name}: the diagnostics do not end whole at step {step}")
        straight = r.path("sig_straight.csv")
        r.run(["run", r.scene, "--steps", str(step), "--dump", straight])
        if read(straight) != read(dump):
            fail(f"{name}: the dump at step {step} differs from a run straight to it")
        if started_at(r, ckpt) != step:
            fail(f"{name}: the checkpoint is not at step {step}")
    print("signals: SIGINT and SIGTERM stop after a whole step, with the checkpoint, dump and diagnostics")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--forcelab", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True, help="scratch folder (emptied first)")
    ap.add_argument("--kills", type=int, default=24)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    r = Runner(a.forcelab, a.scene, a.work)
    check_resume(r)
    check_resume_periodic(r)
    check_hostile(r)
    check_kill(r, a.kills, a.seed)
    check_signals(r)


if __name__ == "__main__":
    main()
