"""Stage 4: each model's stability map and critical dt per integrator and stiffness (forcelab.stability on
its own stability scene), and its critical dt on the seed scene's own state (a small block of the seed
scene at its spacing and parameters, with the seed's integrator) at each of those stiffnesses, for the
seed's comparison per simulated second (seedcost.py). One job per model, stiffness and integrator in the
worker pool; the search brackets from the model's own estimate and bisects to 2% (validation/stability.h)."""
import csv
import math
import os

from . import pool
from .figures import save

SEED_BLOCK = [16, 8, 16]  # particles (x, y, z) of the seed block its critical dt is measured on: 2,048


def run(models, integrators, seed_scene, seed_integrator, python_dir, simd, scenes, options, progress, ranks=0):
    """{"map": [...], "critical": [...], "seed": [...]}: the classified runs and the critical dt rows (dicts,
    as forcelab.stability gives them)."""
    jobs, costs, kinds = [], [], []
    for m in models.values():
        ks = m["stability_stiffnesses"] if not options.get("own") else [m["seed_stiffness"]]
        for rank, k in enumerate(ks, 1):  # the stiffer, the smaller the steps: the dearer
            for i in options.get("integrators") or integrators:
                jobs.append(("stability", dict(model=m["name"], stiffness=k, integrators=[i], scenes=scenes,
                                               grid=options.get("grid", False))))
                costs.append(rank * (4 if i == "rk4" else 1))  # rk4: four evaluations a step
                kinds.append("critical")
            jobs.append(("stability", dict(model=m["name"], stiffness=k, integrators=[seed_integrator],
                                           scenes=scenes, scene=seed_scene, set={"block.0.count": SEED_BLOCK},
                                           grid=False)))
            costs.append(0.5)
            kinds.append("seed")
    out = {"map": [], "critical": [], "seed": []}
    for kind, result in zip(kinds, pool.run_jobs(jobs, costs, python_dir, simd, progress, "studies", ranks)):
        out[kind] += result["critical"]
        if kind == "critical":
            out["map"] += result["map"]
    return out


def with_ratios(c):
    c = dict(c)
    c["measured_over_predicted"] = c["measured_dt"] / c["predicted_dt"] if c["predicted_dt"] > 0 else math.nan
    c["measured_over_estimate"] = c["measured_dt"] / c["estimate_dt"] if c["estimate_dt"] > 0 else math.nan
    return c


def write(data, out):
    """stability_map.csv, stability_critical.csv and seed_critical.csv, as forcelab stability writes the
    first two."""
    files = {"stability_map.csv": data["map"], "stability_critical.csv": [with_ratios(c) for c in data["critical"]],
             "seed_critical.csv": [with_ratios(c) for c in data["seed"]]}
    for name, rows in files.items():
        with open(os.path.join(out, name), "w", newline="") as f:
            if rows:
                w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
                w.writeheader()
                w.writerows({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()} for r in rows)
    return files["stability_critical.csv"], files["seed_critical.csv"]


def figures(plt, data, integrators, labels, out):
    figs = {}
    marks = {"stable": ("o", "tab:green"), "growth": ("^", "tab:orange"), "blowup": ("x", "tab:red")}
    for m, label in labels.items():
        pts = [r for r in data["map"] if r["model"] == m]
        if not pts:
            continue
        used = [i for i in integrators if any(r["integrator"] == i for r in pts)]
        fig, axes = plt.subplots(1, len(used), figsize=(3.2 * len(used), 3.4), sharey=True, squeeze=False)
        for ax, integ in zip(axes[0], used):
            for outcome, (marker, colour) in marks.items():
                sel = [r for r in pts if r["integrator"] == integ and r["outcome"] == outcome]
                ax.scatter([r["dt"] * 1e3 for r in sel], [r["stiffness"] for r in sel], marker=marker,
                           color=colour, s=22, label=outcome)
            crit = sorted((c for c in data["critical"] if c["model"] == m and c["integrator"] == integ),
                          key=lambda c: c["stiffness"])
            ks = [c["stiffness"] for c in crit]
            ax.plot([c["measured_dt"] * 1e3 for c in crit], ks, "k-", lw=1.2, label="measured critical")
            ax.plot([c["predicted_dt"] * 1e3 for c in crit], ks, "b--", lw=1, label="predicted")
            ax.set_xscale("log")
            if all(r["stiffness"] > 0 for r in pts):
                ax.set_yscale("log")
            ax.set_title(integ, fontsize=9)
            ax.set_xlabel("dt (ms)")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][0].set_ylabel(label)
        axes[0][-1].legend(fontsize=6)
        fig.suptitle(f"Stability map, {m}", fontsize=10)
        figs[m] = save(fig, out, f"stability_{m}.png")
    return figs


def tables(critical):
    """The critical dt against theory, and the models' estimates against it (explicit Euler aside: it has
    no stable step of its own, its limit is where growth passes the bound within the run)."""
    crit = [[c["model"], c["integrator"], f"{c['stiffness']:g}", f"{c['measured_dt'] * 1e3:.4g}",
             f"{c['predicted_dt'] * 1e3:.4g}", f"{c['measured_over_predicted']:.4g}", c["theory"],
             f"{c['duration']:.3g}"] for c in critical]
    est = []
    for c in critical:
        if c["integrator"] == "explicit_euler" or not c["estimate_dt"] > 0:
            continue
        ratio = c["measured_over_estimate"]
        verdict = ("conservative" if 1.0 <= ratio <= 3.33 else "NOT conservative" if ratio < 1.0
                   else "conservative, but below 0.3 of the critical dt")
        est.append([c["model"], c["integrator"], f"{c['stiffness']:g}", f"{c['estimate_dt'] * 1e3:.4g}",
                    f"{c['measured_dt'] * 1e3:.4g}", f"{ratio:.3g}", verdict])
    return ((["model", "integrator", "stiffness", "measured critical dt (ms)", "predicted (ms)",
              "measured ÷ predicted", "prediction", "run's simulated s"], crit),
            (["model", "integrator", "stiffness", "stable_dt estimate (ms)", "measured critical (ms)",
              "measured ÷ estimate", "verdict"], est))
