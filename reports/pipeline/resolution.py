"""The resolution study (`make compare FULL=1`, or `reports/resolution.py` alone): wcsph's dam break
(dam_break.wcsph.toml, Martin & Moyce's 2.25 in column) at its spacing times 1, 1/2 and 1/4 to T = 5, the
headline errors' end. The slab keeps its 8 spacings across y (periodic), so each halving has 4 times the
particles. Each run gives the front Z and the residual column's height at the published points' times
(the first step at or past each), the pressure on the back wall (a probe on its face at a tenth of the
column's height, in 5 ms bins) and its wall time; the observed order of each from the three runs is
log2 of the rms difference between the first two over that between the last two."""
import math
import os
import time
import tomllib

import numpy as np

from .sweep import reference_points

T_EARLY = 5.0  # the headline errors' end (validation/cases.cpp's kEarly)
BIN = 0.005  # s, the wall pressure's bins


def overrides(scene, f):
    """The scene at f times its spacing, its slab (y, periodic) f times as thick, its particles' mass f^3
    times (wcsph's default, rho0 dp^3), and the back wall's probe at a tenth of the column's height."""
    block, box, domain = scene["block"][0], scene["box"][0], scene["domain"]
    s = block["spacing"] * f
    thick = lambda v: [v[0], v[1] * f, v[2]]  # noqa: E731
    return {"block.0.spacing": s, "block.0.max": thick(block["max"]), "box.0.spacing": s,
            "box.0.max": thick(box["max"]), "domain.max": thick(domain["max"]),
            "wcsph.particle_mass": 1000.0 * s ** 3,
            "probe": [{"name": "wall", "at": [block["min"][0], 0.5 * block["max"][1] * f, 0.1 * block["max"][2]]}]}


def extent(length, spacing):
    """A block's extent as the scene makes it: a whole number of spacings (core/scene.cpp)."""
    return math.floor(length / spacing * (1.0 + 1e-9)) * spacing


def leading(p, axis, radius):
    """The largest coordinate along axis among the particles p (n x 3) with another within radius: the
    case's front and column height (validation/cases.cpp, leading)."""
    order = np.argsort(-p[:, axis])
    for i in order:
        near = np.abs(p[:, axis] - p[i, axis]) < radius
        d2 = np.sum((p[near] - p[i]) ** 2, axis=1)
        if np.count_nonzero(d2 < radius * radius) > 1:  # itself and another
            return float(p[i, axis])
    return math.nan


def one_run(fl, scene, f, threads, progress):
    with open(scene, "rb") as fh:
        text = tomllib.load(fh)
    block, spacing = text["block"][0], text["block"][0]["spacing"] * f
    # The column's width a and height H0 as its particles fill them, by which the case scales Z and T.
    a = extent(block["max"][0] - block["min"][0], spacing)
    height0, g = extent(block["max"][2] - block["min"][2], spacing), -text["domain"]["gravity"][2]
    t_of_T, t_of_tau = 1.0 / math.sqrt(2 * g / a), 1.0 / math.sqrt(g / a)
    t_end = T_EARLY * t_of_T
    folder = os.path.dirname(scene)
    fronts = [(T, Z) for T, Z in reference_points(os.path.join(folder, "martin_moyce_1952_surge_front.csv"))[1]
              if T * t_of_T <= t_end]
    heights = [(tau, eta) for tau, eta in
               reference_points(os.path.join(folder, "martin_moyce_1952_column_height.csv"))[1]
               if tau * t_of_tau <= t_end]
    sim = fl.Simulation(scene, set=dict(overrides(text, f), **{"simulation.time": t_end}), threads=threads)
    fluid = sim.column("kind") == 0
    radius = 2.0 * spacing
    front, height, bins = [], [], {}
    start = time.perf_counter()
    while sim.run(steps=1):
        t = sim.time
        b = int(t / BIN)
        bins.setdefault(b, []).append(sim.probes()["wall.pressure"])
        due_front = len(front) < len(fronts) and t >= fronts[len(front)][0] * t_of_T
        due_height = len(height) < len(heights) and t >= heights[len(height)][0] * t_of_tau
        if due_front or due_height:
            p = sim.positions[fluid]
            while len(front) < len(fronts) and t >= fronts[len(front)][0] * t_of_T:
                front.append(leading(p, 0, radius) / a)
            near = p[p[:, 0] < radius]
            while len(height) < len(heights) and t >= heights[len(height)][0] * t_of_tau:
                height.append(leading(near, 2, radius) / height0)
        if t >= t_end * (1 - 1e-12):
            break
    wall_s = time.perf_counter() - start
    scale = 1000.0 * g * height0
    pressure = [float(np.mean(v)) / scale for k, v in sorted(bins.items()) if (k + 1) * BIN <= t_end]
    progress(f"spacing x {f:g}: {len(fluid)} particles, {sim.steps_done} steps, {wall_s:.0f} s")
    return {"factor": f, "spacing": spacing, "particles": len(fluid), "steps": sim.steps_done,
            "wall_s": wall_s,
            "front_error": float(np.mean([abs(z / r - 1) for z, (_, r) in zip(front, fronts)])),
            "height_error": float(np.mean([abs(h / r - 1) for h, (_, r) in zip(height, heights)])),
            "front": front, "height": height, "pressure": pressure}


def order(coarse, mid, fine):
    """log2 of the rms difference between the first two series over that between the last two."""
    n = min(len(coarse), len(mid), len(fine))
    d1 = np.sqrt(np.mean((np.array(coarse[:n]) - np.array(mid[:n])) ** 2))
    d2 = np.sqrt(np.mean((np.array(mid[:n]) - np.array(fine[:n])) ** 2))
    return float(math.log2(d1 / d2)) if d2 > 0 else math.inf


def run(fl, scenes, threads, progress, factors=(1.0, 0.5, 0.25)):
    scene = os.path.join(scenes, "dam_break.wcsph.toml")
    rows = [one_run(fl, scene, f, threads, progress) for f in factors]
    orders = {k: order(*(r[k] for r in rows[-3:])) for k in ("front", "height", "pressure")} if len(rows) >= 3 \
        else {}
    return {"rows": rows, "orders": orders}


def table(study):
    """The study's rows, and a line with the observed orders."""
    header = ["spacing", "particles", "steps", "wall s", "front error", "height error",
              "back wall's mean p / rho0 g H0"]
    rows = [[f"x {r['factor']:g} ({r['spacing'] * 1e3:.3g} mm)", f"{r['particles']:,}", f"{r['steps']:,}",
             f"{r['wall_s']:.0f}", f"{r['front_error']:.3g}", f"{r['height_error']:.3g}",
             f"{np.mean(r['pressure']):.4g}"] for r in study["rows"]]
    o = study["orders"]
    line = (f"observed order: front {o['front']:.2f}, column height {o['height']:.2f}, back wall's pressure "
            f"{o['pressure']:.2f}" if o else "")
    return header, rows, line
