#!/usr/bin/env python3
"""Summarises forcelab_bench's JSON output (Google Benchmark) as the README's performance tables.

For each benchmark: the fastest of its repetitions and their median. On a shared machine interference only
adds time, so the fastest is the steadier figure and every ratio here is between fastest times; the median
is shown beside it. The paired benchmarks (BM_Threads: thread scaling; BM_Versus: the baseline, sph and
every other model; BM_Linear: 65,536 against 1,048,576 particles; BM_Skip: a scene without one piece of work
against the scene in full) time their runs one right after the other and give their ratios as counters;
shown is each counter's median over the repetitions (for BM_Threads' speedup, weighed by each repetition's
iterations with the cores alike: speedup()). All figures come from one run. The models are those the JSON
holds benchmarks of, in the order forcelab_bench registered them. Standard library only.
Usage: bench_summary.py reports/results/<machine>/bench.json [more JSON files of the same machine]
"""
import json
import re
import statistics
import sys


class Result:
    def __init__(self, reps):
        times = sorted(r["real_time"] / (1e6 if r["time_unit"] == "ns" else 1.0) for r in reps)
        self.fastest, self.median, self.count = times[0], statistics.median(times), len(times)
        self.counters = min(reps, key=lambda r: r["real_time"])  # the fastest repetition's counters
        self.reps = reps

    def __getitem__(self, key):
        return self.counters.get(key, 0.0)

    def median_of(self, key):
        """A counter's median over the repetitions (for the paired benchmarks, whose counters are the
        measurement)."""
        return statistics.median(r.get(key, 0.0) for r in self.reps)

    def text(self):
        return f"{self.fastest:.1f} ({self.median:.1f})"


def load(*paths):
    """The benchmarks of one or more JSON files of one machine (the context is the first file's)."""
    texts = []
    for path in paths:
        with open(path) as f:
            texts.append(f.read())
    return parse(*texts)


def parse(*texts):
    """load() on the JSON texts themselves."""
    data = {"context": None, "benchmarks": []}
    for text in texts:
        part = json.loads(text)
        data["context"] = data["context"] or part["context"]
        data["benchmarks"] += part["benchmarks"]
    reps = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "iteration":
            reps.setdefault(b["run_name"], []).append(b)
    rows = {}
    for name, r in reps.items():
        m = re.match(r"(BM_\w+)/(.+)/particles:(\d+)(?:/threads:(\d+))?", name)
        if m:
            rows[(m.group(1), m.group(2), int(m.group(3)), int(m.group(4) or 0))] = Result(r)
        elif m := re.match(r"(BM_Linear)/([\w/]+)/threads:(\d+)", name):
            rows[(m.group(1), m.group(2), 0, int(m.group(3)))] = Result(r)
    return data["context"], rows


def speedup(rows, model, n):
    """BM_Threads' 1-thread / 2-thread time for a model and count, and the fraction of its iterations that
    found the two cores alike; None without the benchmark. Each repetition's speedup is a median over its
    own alike iterations, so the repetitions are weighed by how many they had: the weighted median, at which
    half of all alike iterations lie either side (a repetition that found the cores alike in one iteration of
    60 counts for one)."""
    r = rows.get(("BM_Threads", model, n, 0))
    if not r:
        return None
    found = sorted((rep["speedup"], rep["alike"]) for rep in r.reps if rep.get("speedup", 0.0) > 0.0)
    alike = statistics.mean(rep.get("alike", 0.0) for rep in r.reps)
    if not found:
        return None, alike
    half, below = 0.5 * sum(w for _, w in found), 0.0
    for value, w in found:
        below += w
        if below >= half:
            return value, alike


def speedup_text(found):
    """speedup()'s result as text: the speedup, the share of iterations it stands on in brackets."""
    if found is None:
        return "–"
    value, alike = found
    return f"{value:.2f} ({100 * alike:.0f}%)" if value else "– (0%)"


def models(rows):
    """The models of the BM_Step rows, in the order the benchmarks were registered (their family index)."""
    first = {}
    for (kind, model, _, _), r in rows.items():
        if kind == "BM_Step":
            index = min(rep.get("family_index", 0) for rep in r.reps)
            first[model] = min(index, first.get(model, index))
    return sorted(first, key=lambda m: (first[m], m))


def pass_calls(r):
    """How often each of the model's passes ran: (pass, calls) from the <model>.<pass>_calls counters, or
    from range_passes (the ranges pass of spring_mass) in JSON written before them."""
    calls = [(k.split(".", 1)[1][:-len("_calls")], v) for k, v in r.counters.items()
             if "." in k and k.endswith("_calls")]
    if not calls and "range_passes" in r.counters:
        calls = [("ranges", r["range_passes"])]
    return calls


def builds(r):
    """The run's grid builds (the first, 2 warm-up steps and 10 timed), or a dash for a run without them;
    in brackets, how often each of the model's passes ran."""
    text = f"{int(r['grid_builds'])}" if "grid_builds" in r.counters else "–"
    calls = pass_calls(r)
    return text + (" (" + ", ".join(f"{p} {int(c)}" for p, c in calls) + ")" if calls else "")


def main():
    context, rows = load(*sys.argv[1:])
    count = max(r.count for (kind, *_), r in rows.items() if kind == "BM_Step")
    print(f"Machine: {context.get('cpu_model', '?')}, {context.get('num_cpus')} cores, "
          f"{context.get('date', '')[:10]}. ms per step: fastest of {count} randomly interleaved repetitions "
          f"(median in brackets); ratios between fastest times, except those marked paired: medians of ratios "
          f"within pairs of runs made one right after the other. Each run times steps 3 to 12 of the seed "
          f"scene.\n")
    counts = sorted({n for (kind, _, n, _) in rows if kind == "BM_Step"})
    names = models(rows)
    # The baseline reimplemented (BM_BaselineStep) and BM_Versus's ratios: <a>_per_<b> = a's time / b's.
    baseline = next((m for (kind, m, _, _) in sorted(rows) if kind == "BM_BaselineStep"), None)
    versus = [r for (kind, *_), r in rows.items() if kind == "BM_Versus"]
    ratios = [(a, b) for a in names for b in names
              if a != b and (a == baseline or any(f"{a}_per_{b}" in rep for r in versus for rep in r.reps))]
    print("| particles | threads | " + " | ".join(names)
          + (f" | baseline {baseline} | baseline ÷ {baseline}, paired" if baseline else "")
          + "".join(f" | {a} ÷ {b}, paired" for a, b in ratios)
          + " | grid share: " + ", ".join(names)
          + " | grid builds of 13: " + ", ".join(names) + " (each pass's calls) |")
    print("|---" * (4 + len(names) + (2 if baseline else 0) + len(ratios)) + "|")
    for n in counts:
        for t in (1, 2):
            steps = [rows.get(("BM_Step", m, n, t)) for m in names]
            if not any(steps):
                continue
            base, pair = rows.get(("BM_BaselineStep", baseline, n, t)), rows.get(("BM_Versus", "seed", n, t))
            cells = [s.text() if s else "–" for s in steps]
            if baseline:
                cells += [base.text() if base else "–", f"{pair.median_of('speedup'):.2f}" if pair else "–"]
            cells += [f"{pair.median_of(f'{a}_per_{b}'):.2f}" if pair and f"{a}_per_{b}" in pair.counters else "–"
                      for a, b in ratios]
            cells.append(", ".join(f"{100 * s['grid_ms'] / s.fastest:.1f}%" if s else "–" for s in steps))
            cells.append(", ".join(builds(s) if s else "–" for s in steps))
            print(f"| {n:,} | {t} | " + " | ".join(cells) + " |")
    print("\n| model | particles | 1 thread ÷ 2 threads, paired (iterations with the cores alike) |"
          " ns per particle-step (2 threads, median) | stable dt (ms) | wall s per simulated s |")
    print("|---|---|---|---|---|---|")
    for model in names:
        for n in counts:
            two = rows.get(("BM_Step", model, n, 2))
            if not two:
                continue
            stable = two["stable_dt_ms"]
            print(f"| {model} | {n:,} | {speedup_text(speedup(rows, model, n))} | {1e6 * two.median / n:.1f} |"
                  f" {stable:.3f} | {two.fastest / stable:.1f} |")
    linear = sorted((k, r) for k, r in rows.items() if k[0] == "BM_Linear")
    if linear:
        print("\n| model | threads | ns per particle-step at 65,536 | at 1,048,576 | 1,048,576 ÷ 65,536, paired |"
              " pairs per particle, 1,048,576 ÷ 65,536 |")
        print("|---|---|---|---|---|---|")
        for (kind, model, n, t), r in linear:
            ratios = sorted(rep["ratio"] for rep in r.reps)
            pairs = f"{r.median_of('pairs_ratio'):.2f}" if r["pairs_ratio"] else "–"
            print(f"| {model} | {t} | {r.median_of('ns_65536'):.1f} | {r.median_of('ns_1048576'):.1f} |"
                  f" {r.median_of('ratio'):.2f} ({ratios[0]:.2f} to {ratios[-1]:.2f}) | {pairs} |")
    phases = sorted({(k[1], k[2]) for k in rows if k[0] == "BM_Phase"})
    if phases:
        print("\n| phase on its own | model | particles | ms, 1 thread | ms, 2 threads | 1 ÷ 2 threads |")
        print("|---|---|---|---|---|---|")
        for what, n in phases:
            one, two = rows.get(("BM_Phase", what, n, 1)), rows.get(("BM_Phase", what, n, 2))
            if one and two:
                model, phase = what.split("/", 1)
                print(f"| {phase} | {model} | {n:,} | {one.text()} | {two.text()} | {one.fastest / two.fastest:.2f} |")
    skips = sorted((k, r) for k, r in rows.items() if k[0] == "BM_Skip")
    if skips:
        print("\n| skipped work | model | ms/step | same scene in full | saving, paired | grid builds |")
        print("|---|---|---|---|---|---|")
        for (kind, what, n, t), r in skips:
            model, option = what.split("/", 1)
            print(f"| `{option}` | {model} | {r.median_of('ms_changed'):.1f} | {r.median_of('ms_full'):.1f} |"
                  f" {100 * r.median_of('saving'):.0f}% | {builds(r)} of 13 |")


if __name__ == "__main__":
    main()
