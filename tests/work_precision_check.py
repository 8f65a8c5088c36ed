#!/usr/bin/env python3
"""work_precision.py on the committed sweep: it must exit 0, write its summary and one figure per case, and the integrators' observed orders on the oscillator must be their theoretical ones:
explicit Euler 1, leapfrog 2, rk4 4, and symplectic Euler 2 on this linear oscillator's state (it is
leapfrog shifted by half a step, so conjugate to a second-order method; Hairer, Lubich & Wanner 2006, VI.3).
The committed sweep measures 1.05, 2.00, 2.01 and 4.05; 0.15 either way leaves room for a sweep rerun on
other hardware, and none for an order off by one.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

EXPECTED = {"explicit_euler": 1.0, "symplectic_euler": 2.0, "leapfrog": 2.0, "rk4": 4.0}


def fail(message):
    sys.exit(f"work_precision_check: {message}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--script", required=True)
    ap.add_argument("--sweep", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--build", required=True, help="the build whose forcelab module names the headline metrics")
    a = ap.parse_args()
    shutil.rmtree(a.out, ignore_errors=True)
    done = subprocess.run([sys.executable, a.script, a.sweep, "--out", a.out, "--build", a.build], capture_output=True, text=True)
    if done.returncode != 0:
        fail(f"work_precision.py exited {done.returncode}: {done.stderr.strip()[-500:]}")
    with open(os.path.join(a.out, "work_precision.md")) as f:
        text = f.read()
    for integrator, order in EXPECTED.items():
        m = re.search(rf"observed order, {integrator}: (-?[\d.]+)", text)
        if not m:
            fail(f"no observed order for {integrator}")
        if abs(float(m.group(1)) - order) > 0.15:
            fail(f"{integrator}: observed order {m.group(1)}, expected {order:g} +- 0.15")
    cases = re.findall(r"^## (\w+), ", text, re.M)
    for case in set(cases):
        png = os.path.join(a.out, f"work_precision_{case}.png")
        if not os.path.isfile(png):
            fail(f"no figure {png}")
        with open(png, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"{png} is not a PNG")
    print(f"work_precision_check: {len(cases)} case sections; observed orders as expected")


if __name__ == "__main__":
    main()
