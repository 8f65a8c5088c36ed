#!/usr/bin/env python3
"""Reads forcelab's VTK output back with Python's own XML parser and checks it against the run's --dump.

Runs `forcelab run SCENE --steps 6 --vtk DIR --every 3 --dump DUMP`, then checks: run.pvd lists frames 0, 3
and 6 at their times; every frame is PolyData with one vertex per particle and the arrays position (3
components), velocity (3), density, pressure and id, each with one finite value per particle and component;
ids are 0..n-1 in order; and the last frame equals the dump (same state, same id order) value for value.
Exits non-zero with a message on the first failure.
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET


def fail(message):
    sys.exit(f"vtk_check: {message}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--forcelab", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True, help="scratch folder (emptied first)")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    vtk, dump = os.path.join(a.work, "frames"), os.path.join(a.work, "dump.csv")
    subprocess.run([a.forcelab, "run", a.scene, "--steps", "6", "--dt", "0.0005", "--vtk", vtk, "--every", "3",
                    "--dump", dump], check=True, stdout=subprocess.DEVNULL)

    collection = ET.parse(os.path.join(vtk, "run.pvd")).getroot()
    if collection.get("type") != "Collection":
        fail("run.pvd is not a VTK Collection")
    datasets = collection.findall("./Collection/DataSet")
    times = [float(d.get("timestep")) for d in datasets]
    if len(datasets) != 3 or any(abs(t - e) > 1e-12 for t, e in zip(times, [0.0, 0.0015, 0.003])):
        fail(f"expected frames at 0, 0.0015 and 0.003 s, found {times}")

    with open(dump, newline="") as f:
        rows = list(csv.DictReader(f))
    n = len(rows)
    expected = {"position": 3, "velocity": 3, "density": 1, "pressure": 1, "id": 1}
    frame = {}
    for d in datasets:
        root = ET.parse(os.path.join(vtk, d.get("file"))).getroot()
        piece = root.find("./PolyData/Piece")
        if root.get("type") != "PolyData" or piece is None:
            fail(f"{d.get('file')}: not PolyData")
        if int(piece.get("NumberOfPoints")) != n or int(piece.get("NumberOfVerts")) != n:
            fail(f"{d.get('file')}: {piece.get('NumberOfPoints')} points, expected {n}")
        frame = {}
        for arr in piece.iter("DataArray"):
            name = arr.get("Name")
            values = [float(v) for v in arr.text.split()]
            if name in expected:
                if int(arr.get("NumberOfComponents")) != expected[name] or len(values) != n * expected[name]:
                    fail(f"{d.get('file')}: array {name} has {len(values)} values, expected {n * expected[name]}")
                if not all(math.isfinite(v) for v in values):
                    fail(f"{d.get('file')}: array {name} holds a non-finite value")
                frame[name] = values
        missing = set(expected) - set(frame)
        if missing:
            fail(f"{d.get('file')}: missing arrays {sorted(missing)}")
        if frame["id"] != [float(i) for i in range(n)]:
            fail(f"{d.get('file')}: ids are not 0..{n - 1} in order")

    for i, r in enumerate(rows):  # the last frame against the dump
        for name, columns in [("position", "xyz"), ("velocity", ["vx", "vy", "vz"])]:
            for c, col in enumerate(columns):
                if frame[name][3 * i + c] != float(r[col]):
                    fail(f"particle {i}: {name}[{c}] = {frame[name][3 * i + c]} in the last frame, {r[col]} dumped")
        for name in ("density", "pressure"):
            if frame[name][i] != float(r[name]):
                fail(f"particle {i}: {name} = {frame[name][i]} in the last frame, {r[name]} dumped")
    print(f"vtk_check: 3 frames of {n} particles, every field checked")


if __name__ == "__main__":
    main()
