"""The Python module against the command line: the same scene gives the same bytes, bad input raises the
same one-line messages, and the registry, plug-ins, checkpoints and the sweep work from Python.

Run by ctest (python_module) with PYTHONPATH at the build's python/ folder and FORCELAB_EXE, FORCELAB_SOURCE
and FORCELAB_PLUGIN (the Lennard-Jones example built in the tree) in the environment."""
import os
import subprocess

import numpy as np
import pytest

import forcelab

SOURCE = os.environ["FORCELAB_SOURCE"]
EXE = os.environ["FORCELAB_EXE"]
DAM = os.path.join(SOURCE, "scenes", "validation", "dam_break.toml")
SCENES = os.path.join(SOURCE, "scenes", "validation")


def cli(*args):
    done = subprocess.run([EXE, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


@pytest.mark.parametrize("model", ["sph", "spring_mass"])
def test_same_bytes_as_the_command_line(tmp_path, model):
    sim = forcelab.Simulation(DAM, model=model, set={"simulation.steps": 30}, threads=2)
    assert sim.run() == 30
    sim.dump(str(tmp_path / "py.csv"))
    cli("run", DAM, "--model", model, "--steps", "30", "--dump", str(tmp_path / "cli.csv"), "--diagnostics",
        str(tmp_path / "diag.csv"))
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    # the diagnostics: the same numbers as --diagnostics wrote (it writes 17 or 9 significant digits)
    rows = np.genfromtxt(tmp_path / "diag.csv", delimiter=",", names=True)
    d = sim.diagnostics()
    assert len(d["step"]) == 31
    for name in rows.dtype.names:
        assert np.allclose(d[name], rows[name], rtol=1e-8, atol=0), name


def test_particles_as_numpy_in_id_order():
    sim = forcelab.Simulation(DAM, set={"simulation.steps": 5})
    x0 = sim.positions
    assert x0.shape == (len(sim), 3) and x0.dtype == np.float32
    sim.run()
    assert sim.steps_done == 5 and sim.time == pytest.approx(5 * 0.0005)
    x, v = sim.positions, sim.velocities
    assert np.all(np.isfinite(x)) and np.any(x != x0)
    # velocities are what moved the particles: the column falls, so the mean vertical velocity is negative
    assert v[:, 2].mean() < 0
    rho = sim.column("density")
    assert rho.shape == (len(sim),) and 500 < rho.mean() < 1100
    x[0, 0] = 99.0  # a copy: the simulation is not changed
    assert sim.positions[0, 0] != 99.0
    with pytest.raises(forcelab.InputError, match="column 'nonexistent'"):
        sim.column("nonexistent")


def test_initial_state_from_numpy_is_checked_as_init_is(tmp_path):
    x = np.array([[0.01, 0.01, 0.01], [0.013, 0.01, 0.01]])
    v = np.zeros_like(x)
    sim = forcelab.Simulation(DAM, set={"simulation.steps": 3}, positions=x, velocities=v)
    assert len(sim) == 2
    np.testing.assert_array_equal(sim.positions, x.astype(np.float32))
    # the same particles from a CSV through --init give the same bytes
    sim.run()
    sim.dump(str(tmp_path / "py.csv"))
    (tmp_path / "init.csv").write_text("x,y,z\n0.01,0.01,0.01\n0.013,0.01,0.01\n")
    cli("run", DAM, "--steps", "3", "--init", str(tmp_path / "init.csv"), "--dump", str(tmp_path / "cli.csv"))
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    with pytest.raises(forcelab.InputError, match="finite"):
        forcelab.Simulation(DAM, positions=np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(forcelab.InputError, match=r"shape \(N, 3\)"):
        forcelab.Simulation(DAM, positions=np.zeros((4, 2)))


def test_bad_input_raises_the_command_lines_one_line_messages():
    with pytest.raises(forcelab.InputError, match="sph.gas_stiffness") as e:
        forcelab.Simulation(DAM, set={"sph.gas_stiffness": -1.0})
    assert "\n" not in str(e.value)
    with pytest.raises(forcelab.InputError, match="did you mean 'sph'"):
        forcelab.Simulation(DAM, model="sphh")
    with pytest.raises(forcelab.InputError, match="cannot open"):
        forcelab.Simulation("/nonexistent/scene.toml")
    with pytest.raises(forcelab.InputError, match=r"domain.gravity.*nan"):
        forcelab.Simulation(DAM, set={"domain.gravity": [float("nan"), 0, 0]})
    assert issubclass(forcelab.InputError, ValueError)


def test_probes_as_the_command_line_names_them():
    # Lobovsky's tank: sensor 1 dry before the water arrives, the column 0.3 m high (within a quarter spacing).
    sim = forcelab.Simulation(os.path.join(SCENES, "lobovsky_2014.toml"))
    sim.run(steps=1)
    values = sim.probes()
    assert values["sensor1.pressure"] == 0.0 and values["sensor1.fraction"] == 0.0
    assert abs(values["column.height"] - 0.3) < 0.0025
    with pytest.raises(forcelab.InputError, match="offers no interpolation"):
        forcelab.Simulation(os.path.join(SCENES, "lobovsky_2014.toml"), model="spring_mass").probes()


def test_a_failed_run_raises_numerical_error():
    sim = forcelab.Simulation(DAM, set={"simulation.dt": 0.05, "simulation.steps": 50})
    with pytest.raises(forcelab.NumericalError, match="step 1,") as e:
        sim.run()
    assert "\n" not in str(e.value)
    assert e.value.step == 1 and 0 <= e.value.particle < len(sim)
    assert f"particle {e.value.particle}" in str(e.value)


def test_registry_lists_models_and_integrators_with_their_parameters():
    models = {m["name"]: m for m in forcelab.models()}
    assert {"sph", "spring_mass"} <= set(models)
    k = next(p for p in models["sph"]["parameters"] if p["name"] == "gas_stiffness")
    assert k["default"] == 1.5 and k["unit"] == "m^2/s^2"
    assert {"explicit_euler", "symplectic_euler", "leapfrog", "rk4"} <= {i["name"] for i in forcelab.integrators()}


def test_a_plugin_loaded_from_python():
    forcelab.load_plugin(os.environ["FORCELAB_PLUGIN"])
    assert "lennard_jones" in {m["name"] for m in forcelab.models()}
    with pytest.raises(forcelab.InputError, match="already registered"):
        forcelab.load_plugin(os.environ["FORCELAB_PLUGIN"])


def test_checkpoint_and_resume_from_python_give_the_uninterrupted_run(tmp_path):
    whole = forcelab.Simulation(DAM, model="spring_mass", set={"simulation.steps": 40})
    whole.run()
    whole.dump(str(tmp_path / "whole.csv"))
    first = forcelab.Simulation(DAM, model="spring_mass", set={"simulation.steps": 40})
    first.run(steps=20)
    first.checkpoint(str(tmp_path / "half.ckpt"))
    second = forcelab.resume(str(tmp_path / "half.ckpt"))
    assert second.steps_done == 20
    assert second.run() == 20
    second.dump(str(tmp_path / "resumed.csv"))
    assert (tmp_path / "whole.csv").read_bytes() == (tmp_path / "resumed.csv").read_bytes()
    # the command line resumes Python's checkpoint too
    cli("resume", str(tmp_path / "half.ckpt"), "--dump", str(tmp_path / "cli.csv"))
    assert (tmp_path / "whole.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()


def test_sweep_rows_are_the_command_lines_csv_rows(tmp_path):
    # sph's own setting on every case it runs, both ways: every column the same but the wall time (wcsph's
    # tanks would add minutes)
    rows = forcelab.sweep(own=True, model="sph", scenes=SCENES)
    cli("sweep", "--own", "--model", "sph", "--scenes", SCENES, "--out", str(tmp_path / "s.csv"), "--curves",
        str(tmp_path / "c.csv"))
    import csv
    with open(tmp_path / "s.csv", newline="") as f:
        written = list(csv.DictReader(f))
    assert len(rows) == len(written) >= 5
    # a list of cases selects each, in the sweep's order
    assert forcelab.sweep_plan(own=True, case=["oscillator", "spring_pair"], scenes=SCENES) == \
        forcelab.sweep_plan(own=True, case="spring_pair", scenes=SCENES) + \
        forcelab.sweep_plan(own=True, case="oscillator", scenes=SCENES)
    for mine, theirs in zip(rows, written):
        for key, value in theirs.items():
            if key != "wall_s":
                assert mine.get(key, "") == value, (mine["case"], mine["model"], key)
    with open(tmp_path / "c.csv", newline="") as f:
        points = list(csv.DictReader(f))
    ours = [(k, x, y) for k, r in enumerate(rows, 1) for x, y in r["curve"]]
    assert len(ours) == len(points) > 0
    for (k, x, y), p in zip(ours, points):
        assert (str(k), f"{x:.6g}", f"{y:.6g}") == (p["run"], p["x"], p["y"])
    with pytest.raises(forcelab.InputError, match="no such validation case"):
        forcelab.sweep(case="nope", scenes=SCENES)


def test_run_steps_past_the_scenes_end_and_the_notebook_example(tmp_path):
    sim = forcelab.Simulation(DAM, set={"simulation.steps": 4})
    assert sim.run() == 4 and sim.run() == 0  # at the scene's end
    assert sim.run(steps=3) == 3 and sim.steps_done == 7 and sim.scene_steps == 4
    out = tmp_path / "front.png"
    done = subprocess.run([os.sys.executable, os.path.join(SOURCE, "examples", "notebook.py"), "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ctrl_c_stops_a_run_after_a_whole_step():
    code = f"""
import forcelab, numpy as np, sys
sim = forcelab.Simulation({DAM!r}, set={{"simulation.steps": 10000000}})
sim.run(steps=1)
print("started", flush=True)
try:
    sim.run()
except KeyboardInterrupt:
    print("interrupted at step", sim.steps_done, np.isfinite(sim.positions).all(), sim.run(steps=2), flush=True)
"""
    import signal
    import time
    p = subprocess.Popen([os.sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=os.environ)
    assert p.stdout.readline().strip() == "started"
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    words = out.split()
    assert words[:3] == ["interrupted", "at", "step"] and int(words[3]) > 0 and words[4:] == ["True", "2"], out
