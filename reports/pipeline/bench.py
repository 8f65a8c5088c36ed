"""Stage 2: the seed scene's step for every model at several particle counts, 1 and 2 threads
(forcelab_bench, Google Benchmark JSON): ms/step, phase split, thread scaling, each model's step over the
first model's, and the cost per simulated second at each model's stable_dt estimate."""
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import bench_summary  # noqa: E402

from .figures import save  # noqa: E402


def run(build, simd, models, size):
    """The benchmarks' JSON texts: BM_Step and BM_Walls (bench.json), BM_Threads (threads.json)."""
    command = [os.path.join(build, "bench", "forcelab_bench")] + (["--simd", simd] if simd else [])
    counts = "|".join(str(n) for n in size["counts"])
    names = "|".join(re.escape(m) for m in models)
    texts, scratch = {}, tempfile.mkdtemp(prefix="forcelab-bench-")
    steps = f"BM_Step/({names})/particles:({counts})/threads:[12]"
    # BM_Walls: the seed's block in a tank of boundary particles, at 524,288 particles and 2 threads.
    walls = f"|BM_Walls/({names})/particles:524288/threads:2" if 524288 in size["counts"] else ""
    for name, extra in (("bench.json", [f"--benchmark_filter=^({steps}{walls})/",
                                        f"--benchmark_repetitions={size['repetitions']}",
                                        "--benchmark_enable_random_interleaving=true"]),
                        # Thread scaling in pairs: its iterations make the statistics, one repetition is enough.
                        ("threads.json", [f"--benchmark_filter=^BM_Threads/({names})/particles:({counts})/",
                                          "--benchmark_repetitions=1"])):
        path = os.path.join(scratch, name)
        subprocess.run(command + extra + [f"--benchmark_out={path}", "--benchmark_out_format=json"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(path) as f:
            texts[name] = f.read()
    shutil.rmtree(scratch)
    ranks = ranks_run(build, simd, models, size)
    if ranks:
        texts["ranks.txt"] = ranks
    return texts


RANKS_STEPS = 60  # of the seed scene, sph, in each run of the ranks' comparison


def ranks_run(build, simd, models, size):
    """With MPI, the seed scene's sph on 1 rank x 2 threads and on 2 ranks x 1 thread, 3 runs each,
    interleaved: the run summaries (forcelab run), one after another; "" without MPI or the seed's full count."""
    forcelab = os.path.join(build, "apps", "forcelab")
    version = subprocess.run([forcelab, "--version"], capture_output=True, text=True).stdout
    if "sph" not in models or 524288 not in size["counts"] or "mpi: yes" not in version or not shutil.which("mpirun"):
        return ""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    run_cmd = [forcelab] + (["--simd", simd] if simd else []) + [
        "run", os.path.join(root, "scenes", "seed_water.toml"), "--model", "sph", "--steps", str(RANKS_STEPS)]
    env = dict(os.environ)
    if os.geteuid() == 0:  # Open MPI will not start as root unless told twice
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    out = []
    for _ in range(3):
        for command in (run_cmd, ["mpirun", "-q", "-np", "2"] + run_cmd):
            out.append(subprocess.run(command, capture_output=True, text=True, env=env, check=True).stdout)
    return "\n".join(out)


def ranks_summary(text):
    """From ranks_run's summaries: the medians of ms per step on 1 and 2 ranks, and the 2-rank runs' last
    traffic line (halo, rows at builds, imbalance, communication share); None without them."""
    if not text:
        return None
    one, two, traffic = [], [], ""
    for line in text.splitlines():
        m = re.search(r"threads( x (\d+) ranks)?, simd \S+: ([0-9.]+) ms/step", line)
        if m:
            (two if m.group(1) else one).append(float(m.group(3)))
        elif "ranks, per step:" in line:
            traffic = line.strip()
    if not one or not two:
        return None
    median = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
    return {"one": median(one), "two": median(two), "runs": len(one), "traffic": traffic}


def load(texts, out, models):
    """Writes the JSON files into the report's folder, and from their texts the steps by (model,
    particles, threads), the thread scaling by (model, particles), the steps in the tank (BM_Walls) by
    model and the ranks' comparison (ranks_summary)."""
    for name, text in texts.items():
        with open(os.path.join(out, name), "w") as f:
            f.write(text)
    _, rows = bench_summary.parse(texts["bench.json"])
    steps = {(m, n, t): r for (kind, m, n, t), r in rows.items() if kind == "BM_Step"}
    tank = {m: r for (kind, m, _, _), r in rows.items() if kind == "BM_Walls"}
    _, rows = bench_summary.parse(texts["threads.json"])
    counts = sorted({n for (_, n, _) in steps})
    scaling = {(m, n): bench_summary.speedup(rows, m, n) for m in models for n in counts}
    return steps, scaling, tank, ranks_summary(texts.get("ranks.txt", ""))


def threads_of(steps):
    return max(t for (_, _, t) in steps)


def figures(plt, steps, scaling, colours, out):
    models = list(colours)
    counts = sorted({n for (_, n, _) in steps})
    threads = threads_of(steps)
    figs = {}

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for m in models:
        for t, style in ((threads, "-o"), (1, "--s"))[:2 if threads > 1 else 1]:
            pts = [(n, steps[(m, n, t)].fastest) for n in counts if (m, n, t) in steps]
            if pts:
                ax.plot(*zip(*pts), style, color=colours[m], label=f"{m}, {t} thread{'s' if t > 1 else ''}")
    ref = [(n, steps[(models[0], n, threads)].fastest) for n in counts if (models[0], n, threads) in steps]
    if ref:
        n0, t0 = ref[0]
        ax.plot(counts, [t0 * n / n0 for n in counts], ":", color="grey", label="linear in N")
    ax.set(xscale="log", yscale="log", xlabel="particles", ylabel="ms per step", title="Seed scene: cost of a step")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    figs["ms_per_step"] = save(fig, out, "seed_ms_per_step.png")

    fig, ax = plt.subplots(figsize=(7, 4.2))
    phase_names = []
    for m in models:
        for k in steps.get((m, counts[-1], threads), {}).counters:
            if k.endswith("_ms") and k not in ("stable_dt_ms", "sim_s_cost_ms") and k[:-3] not in phase_names:
                phase_names.append(k[:-3])
    order = sorted(phase_names, key=lambda p: ({"grid": 0, "integrate": 2}.get(p, 1), p))
    labels, ticks, x = [], [], 0.0
    cmap = plt.get_cmap("tab10")
    for m in models:
        for n in counts:
            r = steps.get((m, n, threads))
            if not r:
                continue
            bottom = 0.0
            for i, p in enumerate(order):
                share = 100.0 * r[p + "_ms"] / r.fastest
                ax.bar(x, share, bottom=bottom, color=cmap(i), label=p if not labels else None)
                bottom += share
            labels.append(f"{m}\n{n // 1024}k")
            ticks.append(x)
            x += 1
        x += 0.5
    ax.set_xticks(ticks, labels, fontsize=7)
    ax.set(ylabel="% of the step", title=f"Where a step goes ({threads} threads)")
    ax.legend(fontsize=7, loc="lower right")
    figs["phases"] = save(fig, out, "seed_phases.png")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.6))
    for m in models:
        sp = [(n, scaling[(m, n)][0]) for n in counts if scaling.get((m, n)) and scaling[(m, n)][0]]
        if sp:
            a1.plot(*zip(*sp), "-o", color=colours[m], label=m)
        ratio = [(n, steps[(m, n, threads)].fastest / steps[(models[0], n, threads)].fastest)
                 for n in counts if m != models[0] and (m, n, threads) in steps and (models[0], n, threads) in steps]
        if ratio:
            a2.plot(*zip(*ratio), "-o", color=colours[m], label=m)
    a1.axhline(2, ls=":", color="grey")
    a1.set_title("thread scaling: 1 / 2 threads\n(paired, cores alike)")
    a2.set_title(f"each model's step / {models[0]}'s step")
    for a in (a1, a2):
        a.set(xscale="log", xlabel="particles")
        a.grid(True, which="both", alpha=0.3)
        if a.get_lines():
            a.legend(fontsize=8)
    figs["scaling"] = save(fig, out, "seed_scaling_ratio.png")
    return figs


def table(steps, scaling, models):
    """Section 2's speed table: each model's ms/step and step over the first model's, its thread scaling and
    its stable_dt estimate, per particle count."""
    counts = sorted({n for (_, n, _) in steps})
    threads = threads_of(steps)
    first, others = models[0], models[1:]

    def cell(m, n, value):
        r = steps.get((m, n, threads))
        return value(r) if r else "–"

    rows = []
    for n in counts:
        ref = steps.get((first, n, threads))
        rows.append([f"{n:,}"]
                    + [cell(m, n, lambda r: f"{r.fastest:.2f}") for m in models]
                    + [cell(m, n, lambda r: f"{r.fastest / ref.fastest:.2f}") if ref else "–" for m in others]
                    + [bench_summary.speedup_text(scaling.get((m, n))) for m in models]
                    + [cell(m, n, lambda r: f"{r['stable_dt_ms']:.3f}") for m in models])
    header = (["particles", f"{first} ms/step ({threads} thr.)"] + [f"{m} ms/step" for m in others]
              + [f"{m} ÷ {first}" for m in others]
              + [f"{m} 1÷2 threads (cores alike)" for m in models]
              + [f"{m} stable_dt estimate ms" for m in models])
    return header, rows


def pass_table(steps, tank, models):
    """Every pass of every model at 524,288 particles and 2 threads, on the seed scene and in the tank: its
    ms per step, the neighbours per particle and its pair terms per second (the pairs it meets over its
    time: the walls' pass meets the pairs of fluid against boundary alone, wcsph's pair pass those with a
    fluid particle)."""
    rows = []
    for scene, runs in (("seed", {m: steps.get((m, 524288, 2)) for m in models}), ("tank", tank)):
        for m in models:
            r = runs.get(m)
            if not r:
                continue
            for k in sorted(r.counters):
                if k.startswith(m + ".") and k.endswith("_pairs/s"):
                    phase = k[:-len("_pairs/s")]
                    rows.append([scene, m, phase, f"{r.fastest:.2f}", f"{r[phase + '_ms']:.2f}",
                                 f"{r['neighbours']:.1f}", f"{r[k] / 1e9:.3g}"])
    return (["scene", "model", "pass", "ms per step", "pass ms per step", "neighbours per particle",
             "pair terms per second (G)"], rows)
