#!/usr/bin/env python3
"""Runs the report pipeline (reports/report.py) at its tiny size and checks what it wrote: every section of
index.html, every figure produced, referenced from the HTML and from report.md, a PNG on disk, and the raw
data each was drawn from, for every model `forcelab list` prints (with each --plugin, passed on to the report),
and for each model without a validation case a sentence saying so. Exits non-zero with one line naming what is
missing."""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser

SECTIONS = ["machine", "seed", "accuracy", "stability", "pictures", "conclusions"]
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "reports"))
import pipeline.accuracy as accuracy  # noqa: E402
from pipeline.main import TINY_CASES as CASES  # noqa: E402  the cases the tiny report runs
DATA = ["bench.json", "threads.json", "sweep.csv", "sweep_curves.csv", "stability_map.csv",
        "stability_critical.csv", "seed_critical.csv", "work_precision.md", "report.md"]


class Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.images, self.text, self.rows = [], [], [], 0
        self.paras, self.in_para = [], False  # the text of each <p>

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "h2" and "id" in a:
            self.ids.append(a["id"])
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag == "tr":
            self.rows += 1
        if tag == "p":
            self.paras.append("")
            self.in_para = True

    def handle_endtag(self, tag):
        if tag == "p":
            self.in_para = False

    def handle_data(self, data):
        self.text.append(data)
        if self.in_para:
            self.paras[-1] += data


def fail(message):
    print(f"report_check: {message}", file=sys.stderr)
    sys.exit(1)


def list_models(forcelab, env):
    """The models `forcelab list` prints, in its order, each with whether it has a validation case."""
    done = subprocess.run([forcelab, "list"], capture_output=True, text=True, env=env)
    if done.returncode != 0:
        fail(f"forcelab list failed:\n{done.stderr}")
    models, name = {}, None
    for line in done.stdout.splitlines():
        if m := re.match(r"model ([^:\s]+): ", line):
            name = m.group(1)
            models[name] = False
        elif name and (m := re.match(r"  stability map: .*; validation cases: (.*)$", line)):
            models[name] = m.group(1) != "none"
        elif not line.startswith("  "):
            name = None
    if not models:
        fail("forcelab list printed no model")
    return models


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--python", required=True, help="a python3 with matplotlib")
    ap.add_argument("--build", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--plugin", action="append", default=[], metavar="PATH",
                    help="a model plug-in for the report (report.py --plugin; repeatable)")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    forcelab = os.path.join(args.build, "apps", "forcelab")
    env = dict(os.environ)
    if args.plugin:
        paths = [p for p in env.get("FORCELAB_PLUGINS", "").split(":") if p]
        env["FORCELAB_PLUGINS"] = ":".join(paths + [os.path.abspath(p) for p in args.plugin])
    models = list_models(forcelab, env)
    figures = (["seed_ms_per_step.png", "seed_phases.png", "seed_scaling_ratio.png", "seed_cost.png",
                "dam_break_front.png"]
               + [f"work_precision_{c}.png" for c in CASES] + [f"stability_{m}.png" for m in models]
               + [f"run_{s}_{m}.png" for s in ("dam_break", "seed") for m in models])
    # Asked for a SIMD target by name (the best this CPU runs, as forcelab lists it), the report runs on it
    # and names it.
    version = subprocess.run([forcelab, "--version"], capture_output=True, text=True, env=env).stdout
    simd = next(l for l in version.splitlines() if l.startswith("simd targets this CPU runs:")).split(":")[1]
    simd = simd.split(",")[0].strip()
    plugins = [w for p in args.plugin for w in ("--plugin", p)]
    shutil.rmtree(args.out, ignore_errors=True)  # what a run before left there is not this one's
    cache = os.path.join(args.out, "cache")
    command = [args.python, os.path.join(root, "reports", "report.py"), "--size", "tiny", "--build", args.build,
               "--out", args.out, "--simd", simd, "--cache", cache] + plugins
    # Twice: the second run takes every stage but the machine's and the document from the cache, and writes
    # the same data files.
    runs = []
    for _ in range(2):
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            fail(f"the pipeline failed:\n{done.stderr}")
        for k, stage in enumerate(["machine", "bench", "sweep", "stability", "pictures", "report"], 1):
            if f"[{k}/6] {stage}:" not in done.stderr:
                fail(f"no progress line for stage {k}, {stage}")
        runs.append((done.stderr, {name: open(os.path.join(args.out, name), "rb").read() for name in DATA
                                   if name not in ("report.md", "work_precision.md")}))
    for stage in ("bench", "sweep", "stability", "pictures"):
        if re.search(rf"\] {stage}: .*from the cache", runs[0][0]):
            fail(f"the first run took {stage} from the cache of an empty folder")
        if not re.search(rf"\] {stage}: .*from the cache", runs[1][0]):
            fail(f"the second run did not take {stage} from the cache")
    for name, data in runs[0][1].items():
        if runs[1][1][name] != data:
            fail(f"{name} differs between the run and the cached rerun")

    with open(os.path.join(args.out, "index.html")) as f:
        page = Page()
        page.feed(f.read())
    if page.ids != SECTIONS:
        fail(f"sections {page.ids}, expected {SECTIONS}")
    for name in figures:
        if name not in page.images:
            fail(f"index.html does not show {name}")
    for src in page.images:
        path = os.path.join(args.out, src)
        if not os.path.isfile(path):
            fail(f"index.html shows {src}, which is not there")
        with open(path, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"{src} is not a PNG")
    unreferenced = sorted(set(n for n in os.listdir(args.out) if n.endswith(".png")) - set(page.images))
    if unreferenced:
        fail(f"figures not referenced from index.html: {unreferenced}")
    with open(os.path.join(args.out, "report.md")) as f:
        md = f.read()
    for name in figures:
        if f"]({name})" not in md:
            fail(f"report.md does not show {name}")
    for name in DATA:
        if not os.path.isfile(os.path.join(args.out, name)) or os.path.getsize(os.path.join(args.out, name)) == 0:
            fail(f"{name} is missing or empty")
    text = " ".join(" ".join(page.text).split())
    if f"SIMD target {simd}" not in text:  # the target it was asked to run on, as forcelab reported it
        fail(f"index.html does not name the SIMD target {simd} it ran on")
    for needle in ["compiler", "flags", "forcelab version (git)", "OpenMP threads", "per simulated second",
                   "Martin & Moyce"] + list(models):
        if needle not in text:
            fail(f"index.html never mentions '{needle}'")
    for m, has_case in models.items():
        if not has_case and not any(m in p and "no validation case" in p for p in page.paras):
            fail(f"index.html does not say that {m} has no validation case")
    checked = check_numbers(args.out, md, models)
    print(f"report_check: {len(SECTIONS)} sections, {len(page.images)} figures, {page.rows} table rows, "
          f"{len(models)} models, {checked} numbers checked against the raw data")


def table(md, header_start):
    """The rows of the report.md table whose header starts with these cells, each a list of cells."""
    lines = md.splitlines()
    for k, line in enumerate(lines):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[:len(header_start)] == header_start:
            rows = []
            for row in lines[k + 2:]:
                if not row.startswith("|"):
                    break
                rows.append([c.strip() for c in row.strip().strip("|").split("|")])
            return rows
    fail(f"report.md has no table with the header {header_start}")


def check_numbers(out, md, models):
    """The report's numbers against the raw data it wrote: the accuracy table's run counts and seed errors
    against sweep.csv, the seed table's ms/step against bench.json (the fastest repetition), the critical
    dt against stability_critical.csv."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "reports"))
    import bench_summary
    checked = 0
    with open(os.path.join(out, "sweep.csv"), newline="") as f:
        sweep = list(csv.DictReader(f))
    for case, model, metric, runs, seed, *_ in table(md, ["case", "model", "metric", "runs", "scene's setting"]):
        mine = [r for r in sweep if r["case"] == case and r["model"] == model]
        if int(runs) != len(mine):
            fail(f"accuracy table: {case} {model} has {runs} runs, sweep.csv {len(mine)}")
        own = [r for r in mine if r["seed"] == "1" and r["status"] == "ok" and r[metric]]
        if own and seed != f"{float(own[0][metric]):.3g}":
            fail(f"accuracy table: {case} {model} seed {metric} {seed}, sweep.csv {own[0][metric]}")
        checked += 2
    _, rows = bench_summary.load(os.path.join(out, "bench.json"))
    steps = {(m, n, t): r for (kind, m, n, t), r in rows.items() if kind == "BM_Step"}
    threads = max(t for (_, _, t) in steps)
    first = list(models)[0]
    for row in table(md, ["particles", f"{first} ms/step ({threads} thr.)"]):
        n = int(row[0].replace(",", ""))
        r = steps.get((first, n, threads))
        if r and row[1] != f"{r.fastest:.2f}":
            fail(f"seed table: {first} at {n} particles {row[1]} ms/step, bench.json {r.fastest:.4f}")
        checked += 1
    # The seed's cost per simulated second at (b): the step's fastest time over half of a critical dt that
    # seed_critical.csv holds for the model.
    with open(os.path.join(out, "seed_critical.csv"), newline="") as f:
        seed = list(csv.DictReader(f))
    for row in table(md, ["particles", f"{first} (a) at its estimate"]):
        n = int(row[0].replace(",", ""))
        r = steps.get((first, n, threads))
        wanted = {f"{r.fastest / (0.5 * float(c['measured_dt']) * 1e3):.3g}" for c in seed if c["model"] == first}
        if r and row[2] not in wanted:
            fail(f"seed cost table: {first} (b) at {n} particles {row[2]}, from the raw data {sorted(wanted)}")
        checked += 1
    # The committed rows of the cases the report did not run (reports/long_runs.csv), in its per-case table
    # with their own numbers and a line naming where they come from.
    long = accuracy.long_runs({r["case"] for r in sweep})
    if long and "| case | model | metric | recommended setting |" in md:
        shown = {(c, m, k): v for c, m, k, v, *_ in table(md, ["case", "model", "metric", "recommended setting"])}
        for r in long:
            for key, v in shown.items():
                if key[:2] == (r["case"], r["model"]) and v != accuracy.value(r, key[2]):
                    fail(f"per-case table: {key} {v}, reports/long_runs.csv {r.get(key[2])}")
                checked += key[:2] == (r["case"], r["model"])
        if "the committed ones of `reports/long_runs.csv`" not in md:
            fail("report.md does not say where its rows of reports/long_runs.csv come from")
    with open(os.path.join(out, "stability_critical.csv"), newline="") as f:
        critical = list(csv.DictReader(f))
    rows = table(md, ["model", "integrator", "stiffness", "measured critical dt (ms)"])
    if len(rows) != len(critical):
        fail(f"stability table: {len(rows)} rows, stability_critical.csv {len(critical)}")
    for row, c in zip(rows, critical):
        if row[:3] != [c["model"], c["integrator"], c["stiffness"]] or row[3] != f"{float(c['measured_dt']) * 1e3:.4g}":
            fail(f"stability table row {row[:4]} against stability_critical.csv {c}")
        checked += 1
    return checked


if __name__ == "__main__":
    main()
