#!/usr/bin/env python3
"""forcelab under mpirun (Open MPI), end to end.

1. Sweeps: `mpirun -np K forcelab sweep` for K = 2 and 3 (oversubscribed on a 2-core machine) writes the
   CSV of the serial sweep, row for row, but for wall_s, and the same curves file, byte for byte.
2. Stability: `mpirun -np 3 forcelab stability` writes the serial map and critical dt, byte for byte.
3. Errors: a bad option value, an unknown case, an output that cannot be written, a bad scene value and a
   command that does not run on ranks are refused under 3 ranks with exit code 2 and one line on stderr,
   within a time limit (no rank left waiting).
4. Runs: `mpirun -np K forcelab run` for K = 2, 3 and 4 writes the dump of the run on 1 rank, byte for
   byte: sph, spring_mass and wcsph with leapfrog and rk4 on dam_break, wcsph on its own tank (boundary
   particles, periodic along y), a plug-in model (Lennard-Jones), the seed scene (a 32^3 block) with its
   diagnostics too, and Lobovsky's tank with its probes (each measured by the rank that owns its layer).
5. A jet (dam_break's block at 2 m/s down, without gravity or walls, so that particles cross the slabs'
   boundaries all along): the same dump and diagnostics on 3 ranks as on 1, particles migrated, and the
   total momentum conserved to 1e-6 of its size (measured: 5e-9 for sph, 8e-9 for spring_mass, from the
   rounding of the pair sums in float); and the jet round a domain periodic along z (the slabs' neighbours
   wrap), on 2, 3 and 4 ranks.
6. VTK: on 3 ranks, --vtk writes a .pvtp a frame with a piece a rank, listed in run.pvd; VTK's own
   PPolyData reader gives the arrays of 1 rank's .vtp, particle for particle.
7. Checkpoints: written on 2 ranks, the bytes of 1 rank's; resumed on 1, 3 and 4 ranks, the dump of the
   straight run (sph, wcsph). spring_mass's (its contact list saved empty on ranks, listed again with the
   same bits) resumes on 1 and 3 ranks to the straight run's dump. A run on 2 ranks killed with SIGKILL (one
   rank) leaves its last checkpoint, which resumes on 3 ranks to the straight run's dump.
Exits non-zero with a message on the first failure.
"""
import argparse
import csv
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

TIMEOUT_S = 600  # a whole sweep here takes ~10 s; a rank left waiting would hang until this


def fail(message):
    sys.exit(f"mpi_check: {message}")


def run(command, cwd):
    try:
        return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        fail(f"{' '.join(command)} did not finish in {TIMEOUT_S} s (a rank left waiting?)")


def rows_but_wall_time(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    wall = rows[0].index("wall_s")
    return [r[:wall] + r[wall + 1:] for r in rows]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--forcelab", required=True)
    parser.add_argument("--mpirun", required=True)
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--seed", required=True, help="the seed scene")
    parser.add_argument("--plugin", required=True, help="the Lennard-Jones plug-in")
    parser.add_argument("--plugin-scene", required=True)
    parser.add_argument("--work", required=True)
    a = parser.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    mpirun = [a.mpirun, "-q", "--oversubscribe"]  # -q: without mpirun's own notices of a non-zero exit

    # 1. A sweep of two models, with curves, against the serial one.
    sweep = [a.forcelab, "sweep", "--scenes", a.scenes, "--case", "spring_pair", "--case", "dam_break_small",
             "--model", "spring_mass", "--model", "sph"]
    serial = run(sweep + ["--out", "serial.csv", "--curves", "serial_curves.csv"], a.work)
    if serial.returncode != 0:
        fail(f"serial sweep: exit {serial.returncode}: {serial.stderr}")
    reference = rows_but_wall_time(os.path.join(a.work, "serial.csv"))
    if len(reference) < 10:
        fail(f"serial sweep: only {len(reference) - 1} rows")
    for k in (2, 3):
        r = run(mpirun + ["-np", str(k)] + sweep + ["--out", f"np{k}.csv", "--curves", f"np{k}_curves.csv"],
                a.work)
        if r.returncode != 0:
            fail(f"sweep on {k} ranks: exit {r.returncode}: {r.stderr}")
        rows = rows_but_wall_time(os.path.join(a.work, f"np{k}.csv"))
        if rows != reference:
            bad = next((i for i, (x, y) in enumerate(zip(rows, reference)) if x != y), min(len(rows), len(reference)))
            fail(f"sweep on {k} ranks: row {bad} differs from the serial sweep's ({len(rows)} rows against "
                 f"{len(reference)})")
        with open(os.path.join(a.work, "serial_curves.csv"), "rb") as f, \
                open(os.path.join(a.work, f"np{k}_curves.csv"), "rb") as g:
            if f.read() != g.read():
                fail(f"sweep on {k} ranks: its curves differ from the serial sweep's")
        if f"on {k} ranks" not in r.stdout:
            fail(f"sweep on {k} ranks: its summary does not say so: {r.stdout!r}")
        print(f"mpi_check: sweep on {k} ranks: {len(rows) - 1} rows equal to the serial sweep's but wall_s")

    # 2. A short stability study over 3 ranks.
    stability = [a.forcelab, "stability", "--scenes", a.scenes, "--model", "spring_mass", "--integrator",
                 "leapfrog", "--integrator", "symplectic_euler", "--duration-factor", "0.25"]
    os.makedirs(os.path.join(a.work, "s1")), os.makedirs(os.path.join(a.work, "s3"))
    r1 = run(stability + ["--out", "s1"], a.work)
    r3 = run(mpirun + ["-np", "3"] + stability + ["--out", "s3"], a.work)
    for name, r in (("serial", r1), ("3 ranks", r3)):
        if r.returncode != 0:
            fail(f"stability on {name}: exit {r.returncode}: {r.stderr}")
    for name in ("stability_map.csv", "stability_critical.csv"):
        with open(os.path.join(a.work, "s1", name)) as f, open(os.path.join(a.work, "s3", name)) as g:
            x, y = f.read(), g.read()
        if x != y or x.count("\n") < 2:
            fail(f"stability on 3 ranks: {name} differs from the serial one's")
    if r1.stdout != r3.stdout:
        fail("stability on 3 ranks: its table differs from the serial one's")
    print("mpi_check: stability on 3 ranks equal to the serial study")

    dam_break = os.path.join(a.scenes, "dam_break.toml")
    # 3. Bad input under 3 ranks: exit 2, one line, nobody left waiting.
    for what, args in (("an unknown case", sweep + ["--case", "no_such_case"]),
                       ("an unwritable output", sweep + ["--out", "no/such/folder/x.csv"]),
                       ("a bad --threads", sweep + ["--threads", "0"]),
                       ("a bad scene value", [a.forcelab, "run", dam_break, "--set", "simulation.dt=-1"]),
                       ("check on 3 ranks", [a.forcelab, "check", "sph"])):
        r = run(mpirun + ["-np", "3"] + args, a.work)
        lines = [line for line in r.stderr.splitlines() if line.strip()]
        if r.returncode != 2 or len(lines) != 1 or not lines[0].startswith("forcelab:"):
            fail(f"{what} under 3 ranks: exit {r.returncode}, stderr {r.stderr!r} (want 2 and one line)")
        print(f"mpi_check: {what} under 3 ranks: exit 2, {lines[0]}")


    # 4. Runs on 2, 3 and 4 ranks against 1.
    def same_run(name, args, ranks=(2, 3, 4), files=("dump",)):
        def outputs(tag, prefix):
            paths = {f: os.path.join(a.work, f"{name}_{tag}.{f}.csv") for f in files}
            flags = [x for f in files for x in (f"--{f}", paths[f])]
            r = run(prefix + args + flags, a.work)
            if r.returncode != 0:
                fail(f"{name} on {tag}: exit {r.returncode}: {r.stderr.strip()}")
            out = {}
            for f, path in paths.items():
                with open(path, "rb") as g:
                    out[f] = g.read()
            return out, r.stdout
        reference, _ = outputs("1", [])
        said = {}
        for k in ranks:
            got, said[k] = outputs(f"{k}ranks", mpirun + ["-np", str(k)])
            for f in files:
                if got[f] != reference[f]:
                    fail(f"{name}: --{f} on {k} ranks differs from 1 rank's")
        print(f"mpi_check: {name}: {', '.join(files)} on {', '.join(map(str, ranks))} ranks equal to 1 rank's")
        return said

    for model in ("sph", "spring_mass", "wcsph"):
        for integrator in ("leapfrog", "rk4"):
            # wcsph at its stable step (the scene's dt is sph's), reduced over the ranks
            dt = ["--set", 'simulation.dt="auto"'] if model == "wcsph" else []
            same_run(f"dam_break_{model}_{integrator}", [a.forcelab, "run", dam_break, "--model", model,
                                                         "--integrator", integrator, "--steps", "150"] + dt)
    # spring_mass's contact list kept by positions (no skin: the list is not the grid's), decided over ranks
    same_run("spring_mass_list_by_positions", [a.forcelab, "run", dam_break, "--model", "spring_mass", "--steps",
                                               "300", "--set", "grid.skin=0"])
    for integrator in ("leapfrog", "rk4"):
        same_run(f"tank_wcsph_{integrator}", [a.forcelab, "run", os.path.join(a.scenes, "dam_break.wcsph.toml"),
                                              "--integrator", integrator, "--steps", "100"])
    same_run("probes_lobovsky_wcsph", [a.forcelab, "run", os.path.join(a.scenes, "lobovsky_2014.wcsph.toml"),
                                       "--steps", "60", "--probe-every", "10"], ranks=(2, 3), files=("dump", "probes"))
    same_run("lennard_jones", [a.forcelab, "--plugin", a.plugin, "run", a.plugin_scene, "--steps", "100"])
    for model in ("sph", "spring_mass"):
        same_run(f"seed_{model}", [a.forcelab, "run", a.seed, "--model", model, "--steps", "15", "--set",
                                   "block.0.count=[32,32,32]"], ranks=(2, 4), files=("dump", "diagnostics"))

    # 5. A jet through the slabs' boundaries.
    for model in ("sph", "spring_mass"):
        said = same_run(f"jet_{model}", [a.forcelab, "run", dam_break, "--model", model, "--steps", "200",
                                         "--set", "domain.gravity=[0,0,0]", "--set", "walls.enabled=false",
                                         "--set", "block.0.velocity=[0.3,0,-2]"],
                        ranks=(3,), files=("dump", "diagnostics"))
        migrated = [float(m) for m in re.findall(r"([0-9.e+]+) particles migrated", said[3])]
        if not migrated or not migrated[0] >= 1.0:
            fail(f"jet_{model}: {migrated} particles migrated a step (want at least one)")
        with open(os.path.join(a.work, f"jet_{model}_3ranks.diagnostics.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        p0 = [float(rows[0][f"momentum_{c}"]) for c in "xyz"]
        p1 = [float(rows[-1][f"momentum_{c}"]) for c in "xyz"]
        drift = max(abs(x - y) for x, y in zip(p0, p1)) / math.hypot(*p0)
        if not drift <= 1e-6:
            fail(f"jet_{model}: total momentum changed by {drift:.3g} of itself over 200 steps")
        print(f"mpi_check: jet_{model} on 3 ranks: {migrated[0]} particles migrated a step, momentum to {drift:.2g}")
        same_run(f"jet_periodic_z_{model}",
                 [a.forcelab, "run", dam_break, "--model", model, "--steps", "200", "--set", "domain.gravity=[0,0,0]",
                  "--set", "walls.enabled=[true,true,false]", "--set", "domain.periodic=[false,false,true]",
                  "--set", "block.0.velocity=[0.3,0,-2]"])


    # 6. VTK frames as pieces.
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    def frame(path):
        reader = vtk.vtkXMLPPolyDataReader() if path.endswith(".pvtp") else vtk.vtkXMLPolyDataReader()
        reader.SetFileName(path)
        reader.Update()
        data = reader.GetOutput()
        if data.GetNumberOfPoints() == 0:
            fail(f"{path}: VTK reads no points")
        arrays = {"position": vtk_to_numpy(data.GetPoints().GetData())}
        for name in ("velocity", "density", "pressure", "id", "kind"):
            arrays[name] = vtk_to_numpy(data.GetPointData().GetArray(name))
        order = np.argsort(arrays["id"], kind="stable")
        return {k: v[order] for k, v in arrays.items()}

    vtk_args = [a.forcelab, "run", dam_break, "--steps", "20", "--every", "10", "--vtk"]
    for tag, prefix in (("1", []), ("3", mpirun + ["-np", "3"])):
        r = run(prefix + vtk_args + [f"vtk{tag}"], a.work)
        if r.returncode != 0:
            fail(f"--vtk on {tag} ranks: exit {r.returncode}: {r.stderr.strip()}")
    with open(os.path.join(a.work, "vtk3", "run.pvd")) as f:
        listed = re.findall(r'file="([^"]+)"', f.read())
    if listed != [f"frame_{k:05d}.pvtp" for k in range(3)]:
        fail(f"--vtk on 3 ranks: run.pvd lists {listed}")
    for k in range(3):
        one = frame(os.path.join(a.work, "vtk1", f"frame_{k:05d}.vtp"))
        three = frame(os.path.join(a.work, "vtk3", listed[k]))
        for name in one:
            if not np.array_equal(one[name], three[name]):
                fail(f"--vtk on 3 ranks: frame {k}'s {name} differs from 1 rank's")
    print("mpi_check: --vtk on 3 ranks: 3 frames of 3 pieces, read by VTK, equal to 1 rank's")


    # 7. Checkpoints over ranks.
    def must(command, what):
        r = run(command, a.work)
        if r.returncode != 0:
            fail(f"{what}: exit {r.returncode}: {r.stderr.strip()}")
        return r

    def read(name):
        with open(os.path.join(a.work, name), "rb") as f:
            return f.read()

    for model, scene in (("sph", dam_break), ("wcsph", os.path.join(a.scenes, "dam_break.wcsph.toml"))):
        base = [a.forcelab, "run", scene, "--model", model]
        must(base + ["--steps", "100", "--dump", f"ck_{model}_ref.csv"], "straight run")
        must(base + ["--steps", "60", "--checkpoint", f"ck_{model}_1.ckpt"], "checkpoint on 1 rank")
        must(mpirun + ["-np", "2"] + base + ["--steps", "60", "--checkpoint", f"ck_{model}_2.ckpt"],
             "checkpoint on 2 ranks")
        if read(f"ck_{model}_1.ckpt") != read(f"ck_{model}_2.ckpt"):
            fail(f"{model}: the checkpoint written on 2 ranks differs from 1 rank's")
        for k in (1, 3, 4):
            prefix = mpirun + ["-np", str(k)] if k > 1 else []
            must(prefix + [a.forcelab, "resume", f"ck_{model}_2.ckpt", "--steps", "40", "--dump",
                           f"ck_{model}_r{k}.csv"], f"resume on {k} ranks")
            if read(f"ck_{model}_r{k}.csv") != read(f"ck_{model}_ref.csv"):
                fail(f"{model}: resumed on {k} ranks, the dump differs from the straight run's")
        print(f"mpi_check: {model}: checkpoint on 2 ranks = 1 rank's bytes; resumed on 1, 3, 4 ranks = straight run")
    spring = [a.forcelab, "run", dam_break, "--model", "spring_mass"]
    must(spring + ["--steps", "300", "--dump", "ck_spring_ref.csv"], "straight run")
    must(mpirun + ["-np", "2"] + spring + ["--steps", "170", "--checkpoint", "ck_spring.ckpt"], "checkpoint")
    for k in (1, 3):
        prefix = mpirun + ["-np", str(k)] if k > 1 else []
        must(prefix + [a.forcelab, "resume", "ck_spring.ckpt", "--steps", "130", "--dump", f"ck_spring_r{k}.csv"],
             f"resume on {k} ranks")
        if read(f"ck_spring_r{k}.csv") != read("ck_spring_ref.csv"):
            fail(f"spring_mass: resumed on {k} ranks, the dump differs from the straight run's")
    print("mpi_check: spring_mass: checkpoint on 2 ranks resumed on 1, 3 ranks = straight run")

    # SIGKILL one rank of a run that checkpoints every 20 steps.
    steps = 2000
    base = [a.forcelab, "run", dam_break, "--steps", str(steps)]
    must(base + ["--dump", "kill_ref.csv"], "straight run")
    checkpoint = os.path.join(a.work, "kill.ckpt")
    with subprocess.Popen(mpirun + ["-np", "2"] + base + ["--checkpoint", checkpoint, "--checkpoint-every", "20"],
                          cwd=a.work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as job:
        deadline = time.monotonic() + 60
        while not os.path.exists(checkpoint) and time.monotonic() < deadline and job.poll() is None:
            time.sleep(0.01)
        time.sleep(0.2)
        ranks = subprocess.run(["pgrep", "-P", str(job.pid)], capture_output=True, text=True).stdout.split()
        if job.poll() is not None or not ranks:
            fail("the run to kill ended before it was killed (make it longer)")
        os.kill(int(ranks[-1]), signal.SIGKILL)
        job.wait(timeout=TIMEOUT_S)
    if job.returncode == 0:
        fail("mpirun exited 0 with a rank killed")
    r = must(mpirun + ["-np", "3", a.forcelab, "resume", checkpoint, "--dump", "kill_resumed.csv"],
             "resume of the killed run's checkpoint on 3 ranks")
    at = re.search(r"resumed at step (\d+)", r.stdout)
    if not at or not 0 < int(at.group(1)) < steps:
        fail(f"the killed run's checkpoint resumed at {at.group(1) if at else '?'} (want a step inside the run)")
    if read("kill_resumed.csv") != read("kill_ref.csv"):
        fail("the killed run's checkpoint, resumed on 3 ranks, gives another dump than the straight run")
    print(f"mpi_check: a rank killed at about step {at.group(1)}: its checkpoint resumed on 3 ranks = straight run")


if __name__ == "__main__":
    main()
