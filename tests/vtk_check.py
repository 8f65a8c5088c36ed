#!/usr/bin/env python3
"""Reads forcelab's VTK output back with VTK's own readers and checks it against the run's --dump.

Runs `forcelab run SCENE --steps 6 --vtk DIR --every 3 --dump DUMP`, then checks: run.pvd (parsed as XML,
as ParaView reads it) lists the frames 0, 3 and 6 at their times; VTK's vtkXMLPolyDataReader reads
every frame as one vertex per particle with the arrays velocity (3 components), density, pressure, id and kind,
each with one finite value per particle and component; ids are 0..n-1 in order; and the last frame equals
the dump (same state, same id order) value for value. Needs VTK's Python bindings (Debian: python3-vtk9). Exits non-zero with a message on the first failure.
"""
import argparse
import csv
import math
import os
import shutil
import struct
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
    try:
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError:
        fail("VTK's Python bindings are not importable by this python3 (install python3-vtk9)")
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    frames, dump = os.path.join(a.work, "frames"), os.path.join(a.work, "dump.csv")
    subprocess.run([a.forcelab, "run", a.scene, "--steps", "6", "--dt", "0.0005", "--vtk", frames, "--every", "3",
                    "--dump", dump], check=True, stdout=subprocess.DEVNULL)

    # The collection, parsed as ParaView does (VTK's Python bindings do not wrap vtkXMLCollectionReader).
    collection = ET.parse(os.path.join(frames, "run.pvd")).getroot()
    if collection.get("type") != "Collection":
        fail("run.pvd is not a VTK Collection")
    datasets = collection.findall("./Collection/DataSet")
    times = [float(d.get("timestep")) for d in datasets]
    if len(times) != 3 or any(abs(t - e) > 1e-12 for t, e in zip(times, [0.0, 0.0015, 0.003])):
        fail(f"expected frames at 0, 0.0015 and 0.003 s in run.pvd, found {times}")

    with open(dump, newline="") as f:
        rows = list(csv.DictReader(f))
    n = len(rows)
    expected = {"velocity": 3, "density": 1, "pressure": 1, "id": 1, "kind": 1}
    for d in datasets:
        path = os.path.join(frames, d.get("file"))
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(path)
        reader.Update()
        if reader.GetErrorCode() != 0:
            fail(f"{path}: VTK's reader reports error {reader.GetErrorCode()}")
        poly = reader.GetOutput()
        if poly.GetNumberOfPoints() != n or poly.GetNumberOfVerts() != n:
            fail(f"{path}: {poly.GetNumberOfPoints()} points and {poly.GetNumberOfVerts()} vertices, expected {n}")
        frame = {"position": vtk_to_numpy(poly.GetPoints().GetData())}
        data = poly.GetPointData()
        for name, components in expected.items():
            arr = data.GetArray(name)
            if arr is None:
                fail(f"{path}: no array {name}")
            if arr.GetNumberOfComponents() != components or arr.GetNumberOfTuples() != n:
                fail(f"{path}: array {name} is {arr.GetNumberOfTuples()} x {arr.GetNumberOfComponents()}, "
                     f"expected {n} x {components}")
            frame[name] = vtk_to_numpy(arr)
        for name, values in frame.items():
            if not all(math.isfinite(float(v)) for v in values.ravel()):
                fail(f"{path}: array {name} holds a non-finite value")
        if [int(i) for i in frame["id"]] != list(range(n)):
            fail(f"{path}: ids are not 0..{n - 1} in order")

    def f32(text):  # the dump's 9 significant digits are the float exactly
        return struct.unpack("<f", struct.pack("<f", float(text)))[0]

    for i, r in enumerate(rows):  # the last frame against the dump
        for name, columns in [("position", "xyz"), ("velocity", ["vx", "vy", "vz"])]:
            for c, col in enumerate(columns):
                if float(frame[name][i][c]) != f32(r[col]):
                    fail(f"particle {i}: {name}[{c}] = {frame[name][i][c]} in the last frame, {r[col]} dumped")
        for name in ("density", "pressure", "kind"):
            if float(frame[name][i]) != f32(r[name]):
                fail(f"particle {i}: {name} = {frame[name][i]} in the last frame, {r[name]} dumped")
    print(f"vtk_check: 3 frames of {n} particles read by VTK, every field checked against the dump")


if __name__ == "__main__":
    main()
