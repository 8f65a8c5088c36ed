"""The seed's comparison per simulated second: each model's step on the seed scene (the bench) at two
steps, (a) its own stable_dt estimate and (b) the same fraction of its critical dt measured on the seed
scene's own state (its spacing and parameters, a small block of it; stability.py), for every stiffness of
its stability map. A step's cost is measured at the seed's stiffness only and taken for every stiffness:
the particles and their neighbours are the same."""
from .bench import threads_of
from .figures import save

FRACTION = 0.5  # (b): this fraction of each model's measured critical dt, the same for every model


def critical(seed_rows):
    """The seed scene's measured critical dt [s] by (model, stiffness); where none was found, absent."""
    return {(c["model"], c["stiffness"]): c["measured_dt"] for c in seed_rows if c["measured_dt"] > 0}


def cost(r, dt_s):
    """Wall seconds per simulated second of a step of r.fastest ms at dt_s seconds."""
    return r.fastest / (dt_s * 1e3)


def table(steps, seed_rows, models, seed_stiffness):
    """Per particle count and model: (a) at the estimate, (b) at FRACTION of the measured critical dt at the
    seed's stiffness, and the other models' cost over the first's at both."""
    crit = critical(seed_rows)
    counts = sorted({n for (_, n, _) in steps})
    threads = threads_of(steps)
    first = models[0]
    rows = []
    for n in counts:
        a, b = {}, {}
        for m in models:
            r = steps.get((m, n, threads))
            c = crit.get((m, seed_stiffness[m]))
            a[m] = cost(r, r["stable_dt_ms"] / 1e3) if r and r["stable_dt_ms"] > 0 else None
            b[m] = cost(r, FRACTION * c) if r and c else None
        row = [f"{n:,}"]
        for m in models:
            row += [f"{a[m]:.3g}" if a[m] else "–", f"{b[m]:.3g}" if b[m] else "–"]
        for m in models[1:]:
            for d in (a, b):
                row.append(f"{d[m] / d[first]:.2f}" if d[m] and d[first] else "–")
        rows.append(row)
    header = ["particles"]
    for m in models:
        header += [f"{m} (a) at its estimate", f"{m} (b) at {FRACTION:g} of its measured critical dt"]
    for m in models[1:]:
        header += [f"{m} ÷ {first} (a)", f"{m} ÷ {first} (b)"]
    return header, rows


def ratios(steps, seed_rows, models):
    """(b)'s cost of each other model over the first's at every particle count and pair of stiffnesses:
    {(model, particles, its stiffness, the first's stiffness): ratio}."""
    crit = critical(seed_rows)
    threads = threads_of(steps)
    first = models[0]
    out = {}
    for (m, n, t), r in steps.items():
        f = steps.get((first, n, t))
        if m == first or t != threads or not f:
            continue
        for (cm, k), c in crit.items():
            if cm != m:
                continue
            for (cf, kf), c0 in crit.items():
                if cf == first:
                    out[(m, n, k, kf)] = cost(r, FRACTION * c) / cost(f, FRACTION * c0)
    return out


def matrix(found, models, names):
    """(b)'s ratios as a table per other model: a row per particle count and stiffness of that model, a
    column per stiffness of the first."""
    first, tables = models[0], {}
    for m in models[1:]:
        mine = {key: v for key, v in found.items() if key[0] == m}
        if not mine:
            continue
        ks_first = sorted({key[3] for key in mine})
        rows = [[f"{n:,}", f"{k:g}"] + [f"{mine[(m, n, k, kf)]:.2f}" for kf in ks_first]
                for n in sorted({key[1] for key in mine}) for k in sorted({key[2] for key in mine if key[1] == n})]
        tables[m] = (["particles", f"{m} {names[m]}"] + [f"{first} {names[first]} {kf:g}" for kf in ks_first], rows)
    return tables


def verdict(found, models, names):
    """A sentence per other model, from (b): where it costs less per simulated second than the first and
    where it does not (10% either way is the noise of these timings)."""
    first, text = models[0], []
    for m in models[1:]:
        mine = {key: v for key, v in found.items() if key[0] == m}
        if not mine:
            continue
        def at(key):
            _, n, k, kf = key
            return f"{names[m]} {k:g} against {names[first]} {kf:g} at {n:,} particles ({mine[key]:.2f}×)"
        less = [key for key, v in sorted(mine.items()) if v < 0.9]
        more = [key for key, v in mine.items() if v > 1.1]
        low, high = min(mine, key=mine.get), max(mine, key=mine.get)
        text.append(f"{m} costs less per simulated second than {first} at {len(less)} of the {len(mine)} pairings "
                    "of their stiffnesses and particle counts" + (": " + "; ".join(map(at, less)) if less else "")
                    + f", more at {len(more)} and about the same (within 10%) at {len(mine) - len(less) - len(more)}; "
                    f"from {at(low)} to {at(high)}.")
    return " ".join(text)


def figure(plt, steps, seed_rows, colours, seed_stiffness, out):
    """Wall s per simulated s against particle count: (a) dashed, (b) solid, at the seed's stiffness."""
    crit = critical(seed_rows)
    threads = threads_of(steps)
    counts = sorted({n for (_, n, _) in steps})
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for m, colour in colours.items():
        rs = [(n, steps[(m, n, threads)]) for n in counts if (m, n, threads) in steps]
        a = [(n, cost(r, r["stable_dt_ms"] / 1e3)) for n, r in rs if r["stable_dt_ms"] > 0]
        if a:
            ax.plot(*zip(*a), "--s", color=colour, label=f"{m}, (a) at its estimate")
        c = crit.get((m, seed_stiffness[m]))
        if c:
            ax.plot(*zip(*[(n, cost(r, FRACTION * c)) for n, r in rs]), "-o", color=colour,
                    label=f"{m}, (b) at {FRACTION:g} of its measured critical dt")
    ax.set(xscale="log", yscale="log", xlabel="particles", ylabel="wall s per simulated s",
           title=f"Seed scene: cost per simulated second ({threads} threads)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return save(fig, out, "seed_cost.png")
