"""Section 3's tables from the sweep's rows: each case's headline error against run time, the cost of
reaching each target error, the recommended setting (chosen on the case the registry marks, run on every
case) and the effect of each scene option the sweep toggles. Cases, metrics and targets come from the
registry's validation cases (forcelab.validation_cases()); a setting is a sweep row's setting column."""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import work_precision  # noqa: E402

TARGETS = [0.02, 0.05, 0.10]  # the headline errors whose cheapest run the report states
# Rows of the cases too long for the default report (forcelab sweep --own --full), each with the version that
# ran it and the machine (its threads) it ran on: the per-case table takes them for the cases a report does
# not run.
LONG_RUNS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "long_runs.csv")


def value(r, metric):
    return f"{float(r[metric]):.3g}" if r["status"] == "ok" and r.get(metric) else r["status"]


def overview(groups, headline):
    rows = []
    for (case, model), runs in groups.items():
        front = work_precision.pareto(runs)
        s = next((r for r in runs if r["seed"] == "1"), None)
        rows.append([case, model, headline[case], len(runs),
                     f"{s['error']:.3g}" if s and math.isfinite(s["error"]) else (s["status"] if s else "–"),
                     f"{front[-1]['error']:.3g}" if front else "–", f"{front[-1]['wall']:.3g}" if front else "–",
                     work_precision.setting(front[-1]) if front else "–"])
    return (["case", "model", "metric", "runs", "scene's setting", "best", "best run's wall s",
             "best run's setting"], rows)


def costs(groups, cases):
    """Wall s per simulated s of the cheapest run reaching each of TARGETS, for the cases with a target on
    their headline metric, and where the front bends."""
    rows = []
    for (case, model), runs in groups.items():
        if cases[case]["headline"] not in cases[case]["targets"]:
            continue
        front = work_precision.pareto(runs)
        bend = work_precision.bend(front) if front else None
        rows.append([case, model, runs[0]["particles"]]
                    + [(f"{c['cost']:.3g} ({work_precision.setting(c)})" if (c := work_precision.cheapest(runs, t))
                        else "not reached") for t in TARGETS]
                    + [f"error {bend['error']:.3g} at {bend['cost']:.3g} ({work_precision.setting(bend)})"
                       if bend else "–"])
    return (["case", "model", "particles"] + [f"{t:.0%} error" for t in TARGETS] + ["the front bends"], rows)


def own_spacing(rows):
    """Each (case, model)'s scene spacing: that of its seed-setting run."""
    return {(r["case"], r["model"]): r["spacing"] for r in rows if r["seed"] == "1"}


def recommended(rows, cases):
    """Each model's recommended setting: its run at dt "auto" and its scene's spacing with the lowest headline
    error on the case that chooses the setting. A list of {case, model, setting}, in the rows' model order."""
    spacing = own_spacing(rows)
    choose = [c for c in cases.values() if c["chooses_setting"]]
    if not choose:
        return []
    case = choose[0]
    ok = [r for r in rows if r["case"] == case["name"] and r["status"] == "ok" and r.get("dt_auto")
          and r.get(case["headline"]) and r["spacing"] == spacing.get((r["case"], r["model"]))]
    recs = []
    for model in dict.fromkeys(r["model"] for r in ok):
        best = min((r for r in ok if r["model"] == model), key=lambda r: float(r[case["headline"]]))
        recs.append(dict(case=case["name"], model=model, setting=best["setting"]))
    return recs


def per_case(rows, cases, recs):
    """Each model's headline and targeted metrics on each case at its recommended setting (at the case's own
    spacing) and at its seed setting, against the case's targets."""
    spacing = own_spacing(rows)
    table = []
    for rec in recs:
        for name, case in cases.items():
            here = [r for r in rows if r["case"] == name and r["model"] == rec["model"]]
            seed = next((r for r in here if r["seed"] == "1"), None)
            at = next((r for r in here if r["setting"] == rec["setting"]
                       and r["spacing"] == spacing.get((name, rec["model"]))), None)
            if not (at or seed):
                continue
            for metric in dict.fromkeys([case["headline"]] + list(case["targets"])):
                goal = case["targets"].get(metric)
                met = "–"
                if goal and at and at["status"] == "ok" and at.get(metric):
                    met = "met" if float(at[metric]) <= goal else f"not met ({float(at[metric]):.3g})"
                table.append([name, rec["model"], metric, value(at, metric) if at else "not run",
                              value(seed, metric) if seed else "not run", f"<= {goal:g}" if goal else "–", met])
    return (["case", "model", "metric", "recommended setting", "seed setting", "target", "met"], table)


def long_runs(ran, path=LONG_RUNS):
    """The committed rows (LONG_RUNS) of the cases not in `ran` (those a report ran), as sweep rows with
    their 'version' and 'machine'."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return [r for r in csv.DictReader(f) if r["case"] not in ran]


def option_effects(rows, cases):
    """For each item a setting adds (a scene override, say), the pairs of runs at dt "auto" and their
    scene's spacing that differ by that item alone: {item: (header, rows)}."""
    spacing = own_spacing(rows)
    auto = [r for r in rows if r.get("dt_auto") and r["spacing"] == spacing.get((r["case"], r["model"]))]
    by = {(r["case"], r["model"], frozenset(r["setting"].split(", "))): r for r in auto}
    effects = {}
    for (case, model, items), with_it in by.items():
        for item in items:
            without = by.get((case, model, items - {item}))
            if without is None or "=" not in item:
                continue
            shared = ", ".join(i for i in with_it["setting"].split(", ") if i != item)
            for metric in dict.fromkeys([cases[case]["headline"]] + list(cases[case]["targets"])):
                effects.setdefault(item, []).append([case, model, shared, metric, value(without, metric),
                                                     value(with_it, metric)])
    return {item: (["case", "model", "setting", "metric", "without", f"with {item}"], table)
            for item, table in effects.items()}
