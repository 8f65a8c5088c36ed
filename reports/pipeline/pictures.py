"""Stage 5: four states of the dam break and of the seed scene for every model (the first and after each
third of its steps), run through the module: x, z and speed of every particle. A model for which the
scene's dt is unstable (the run guard raises NumericalError) runs at its own stable step (dt = "auto")."""
import os

from .figures import save


def run(fl, root, size, models, progress):
    shots, auto = {}, []
    scenes = {"dam_break": (os.path.join(root, "scenes", "validation", "dam_break.toml"), size["dam_steps"], {}),
              "seed": (os.path.join(root, "scenes", "seed_water.toml"), size["seed_steps"],
                       {"block.0.count": list(size["seed_block"])})}
    total, done = len(scenes) * len(models), 0
    for name, (scene, steps, sets) in scenes.items():
        for m in models:
            for extra in ({}, {"simulation.dt": "auto"}):
                sim = fl.Simulation(scene, model=m, set={**sets, **extra})
                frames = []
                try:
                    for k in range(4):
                        if k:
                            sim.run(steps=max(1, steps // 3))
                        x, v = sim.positions, sim.velocities
                        frames.append((sim.time, (x[:, 0], x[:, 2], (v * v).sum(axis=1) ** 0.5)))
                    break
                except fl.NumericalError:
                    auto.append((name, m))
            shots[(name, m)] = frames
            done += 1
            progress.update(done / total, f"{done}/{total} runs")
    return shots, auto


def figures(plt, shots, out, limit=20000):
    figs = {}
    for (name, m), data in shots.items():
        vmax = max(max(s) for _, (_, _, s) in data) or 1.0
        xs = [v for _, (x, _, _) in data for v in (x.min(), x.max())]
        zs = [v for _, (_, z, _) in data for v in (z.min(), z.max())]
        aspect = (max(zs) - min(zs)) / max(max(xs) - min(xs), 1e-9)
        fig, axes = plt.subplots(2, 2, figsize=(10, 1.2 + 2 * 4.2 * min(max(aspect, 0.15), 1.0)), sharex=True,
                                 sharey=True, squeeze=False)
        for ax, (t, (x, z, s)) in zip(axes.flat, data):
            step = max(1, len(x) // limit)  # subsample large sets
            sc = ax.scatter(x[::step], z[::step], c=s[::step], s=2, cmap="viridis", vmin=0.0, vmax=vmax,
                            linewidths=0)
            ax.set_title(f"t = {t:.3f} s", fontsize=9)
            ax.set_aspect("equal")
        for ax in axes[1]:
            ax.set_xlabel("x (m)")
        for ax in axes[:, 0]:
            ax.set_ylabel("z (m)")
        fig.colorbar(sc, ax=axes.ravel().tolist(), label="speed (m/s)", shrink=0.8)
        n = len(data[0][1][0])
        fig.suptitle(f"{name.replace('_', ' ')}, {m}: side view, {len(range(0, n, max(1, n // limit))):,} of "
                     f"{n:,} particles", fontsize=10)
        figs[(name, m)] = save(fig, out, f"run_{name}_{m}.png", tight=False)
    return figs
