"""The moving window (issue 18 item 2) against the full model: statistics, cost per metre, memory.

``--accuracy`` (default) runs each acceptance case with ``run.domain = "full"`` and ``"window"``
(:mod:`pantocat.dynamics.window`) and prints a Markdown table of the relative differences of
the statistics (mean, σ, max and min of the filtered force, uplift at the supports; every
pantograph of the train) against the full model, with the window's spans and the thread CPU
time of each whole run (statics and output included).

``--cost`` runs passes over 1, 10 and 50 km of a repeated EN 50318 line (the catalog line with
``repeat`` raised, 300 km/h, from 240 m to 240 m before the end, statistics over the last two
spans before that) with the window, each in a subprocess, and prints the thread CPU time per
simulated metre, the stepping's realtime factor and the peak resident memory (``ru_maxrss``);
then EN 50318 (20 spans) at 300 km/h full and windowed, interleaved, best of ``--repeats``.

``--reflection`` prints the end dashpot's reflection on a plain wire (:mod:`pantocat.dynamics.window`,
``reflection_test``).

The tables of docs/numerics.md "Moving window" are this script's output (machine stated there;
run under ``nice``: thread CPU time, not wall time, is the measure on a shared machine).

Run: ``nice -n 10 python benchmarks/window.py [--accuracy] [--cost] [--reflection] [--km 1 10 50]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import pantocat
from pantocat.catalog import get
from pantocat.model.pantograph import Pantograph
from pantocat.signals.statistics import contact_force_statistics

FIELDS = ("mean_N", "std_N", "max_N", "min_N", "max_uplift_support_mm")
CASES = (
    ("en50318-2002", {"run.speed_kmh": 250.0}, "EN 50318, 250 km/h"),
    ("en50318-2002", {"run.speed_kmh": 300.0}, "EN 50318, 300 km/h"),
    ("benchmark-55m", {}, "benchmark-55m, 320 km/h"),
    ("fokstua-s20c1", {}, "Fokstua, WBL88, 130 km/h"),
    ("fokstua-s20c1", {"pantograph": "wbl85"}, "Fokstua, WBL85, 130 km/h"),
    ("en50318-two-pantographs", {}, "two pantographs 200 m apart, 320 km/h"),
    ("en50318-overlap", {}, "three-span overlap, 300 km/h"),
)


def _case(name: str, changes: dict[str, object]) -> pantocat.Case:
    case = pantocat.load_case(name)
    if "pantograph" in changes:  # a catalog pantograph in place of the case's
        panto = Pantograph.model_validate(get(str(changes["pantograph"]), "pantograph").data)
        changes = {**{k: v for k, v in changes.items() if k != "pantograph"},
                   "pantograph": panto.model_dump()}
    return pantocat.replace(case, changes) if changes else case


def accuracy() -> list[dict[str, object]]:
    """Full against window on every acceptance case."""
    rows = []
    for name, changes, label in CASES:
        case = _case(name, changes)
        out = {}
        for domain in ("full", "window"):
            variant = pantocat.replace(case, {"run.domain": domain})
            t0 = time.thread_time()
            ds = pantocat.simulate(variant)
            cpu = time.thread_time() - t0
            stats = [contact_force_statistics(ds, case.statistics, pantograph=k)
                     for k in range(len(case.train.pantograph_distances))]
            out[domain] = (stats, cpu, ds.attrs)
        worst = {f: 0.0 for f in FIELDS}
        for full, win in zip(out["full"][0], out["window"][0], strict=True):
            for f in FIELDS:
                a, b = getattr(full, f), getattr(win, f)
                worst[f] = max(worst[f], abs(b - a) / max(abs(a), 1e-12) * 100.0)
        attrs = out["window"][2]
        rows.append({"case": label, "domain": attrs.get("domain"),
                     "spans": attrs.get("window_spans", "-"),
                     "reason": attrs.get("domain_reason", ""), **worst,
                     "cpu_full_s": out["full"][1], "cpu_window_s": out["window"][1]})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def accuracy_table(rows: list[dict[str, object]]) -> str:
    lines = ["| case | run as | window spans | mean | σ | max | min | uplift | CPU full / window [s] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diffs = " | ".join(f"{float(r[f]):.3f} %" for f in FIELDS)  # type: ignore[arg-type]
        lines.append(f"| {r['case']} | {r['domain']} | {r['spans']} | {diffs} | "
                     f"{float(r['cpu_full_s']):.1f} / {float(r['cpu_window_s']):.1f} |")  # type: ignore[arg-type]
    return "\n".join(lines)


def long_case(km: float) -> pantocat.Case:
    """EN 50318's line repeated to about ``km`` kilometres, 300 km/h, windowed."""
    case = pantocat.load_case("en50318-2002")
    span = case.catenary.spans[0]
    n = max(round(km * 1000.0 / span.length), 12)
    length = n * span.length
    end = length - 240.0
    spans = [{**span.model_dump(mode="json"), "repeat": n}]
    return pantocat.replace(case, {"catenary.spans": spans, "run.end_position": end,
                                   "statistics.section": [end - 2 * span.length, end],
                                   "run.domain": "window", "run.speed_kmh": 300.0})


def one_pass(km: float) -> dict[str, float]:
    """One windowed pass (run in a subprocess by :func:`cost`)."""
    case = long_case(km)
    t0 = time.thread_time()
    ds = pantocat.simulate(case)
    cpu = time.thread_time() - t0
    metres = case.run.end_position - case.run.start_position
    return {"km": km, "metres": metres, "cpu_s": cpu, "cpu_ms_per_m": cpu / metres * 1e3,
            "stepping_s": float(ds.attrs["wall_s"]),
            "realtime_factor": float(ds.attrs["simulated_s"]) / float(ds.attrs["wall_s"]),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "shifts": int(ds.attrs["window_shifts"]), "systems": int(ds.attrs["window_systems"])}


def cost(kms: list[float], repeats: int) -> tuple[list[dict[str, float]], list[dict[str, float]]]:
    """Passes over ``kms`` in subprocesses, then full against window on EN 50318."""
    passes = []
    # a first short pass compiles / loads the kernel cache outside the measured subprocesses
    one_pass(1.0)
    for km in kms:
        proc = subprocess.run([sys.executable, __file__, "--one-pass", str(km)], check=True,
                              capture_output=True, text=True)
        passes.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        print(json.dumps(passes[-1]), file=sys.stderr, flush=True)
    base = pantocat.load_case("en50318-2002")
    timings: dict[str, list[tuple[float, float]]] = {"full": [], "window": []}
    for _ in range(repeats):
        for domain in ("full", "window"):
            variant = pantocat.replace(base, {"run.domain": domain})
            t0 = time.thread_time()
            ds = pantocat.simulate(variant)
            cpu = time.thread_time() - t0
            timings[domain].append((cpu, float(ds.attrs["simulated_s"]) / float(ds.attrs["wall_s"])))
    realtime = [{"domain": d, "best_cpu_s": min(t[0] for t in ts),
                 "median_cpu_s": sorted(t[0] for t in ts)[len(ts) // 2],
                 "best_realtime_factor": max(t[1] for t in ts)} for d, ts in timings.items()]
    return passes, realtime


def cost_tables(passes: list[dict[str, float]], realtime: list[dict[str, float]]) -> str:
    lines = ["| line | pass [m] | shifts | thread CPU [s] | CPU per metre [ms/m] | "
             "stepping realtime factor | peak RSS [MB] |", "|---|---|---|---|---|---|---|"]
    for p in passes:
        lines.append(f"| {p['km']:g} km | {p['metres']:.0f} | {p['shifts']} | {p['cpu_s']:.1f} | "
                     f"{p['cpu_ms_per_m']:.2f} | {p['realtime_factor']:.1f} | {p['peak_rss_mb']:.0f} |")
    lines += ["", "| EN 50318, 300 km/h | best thread CPU, whole run [s] | median [s] | "
              "best stepping realtime factor |", "|---|---|---|---|"]
    for r in realtime:
        lines.append(f"| {r['domain']} | {r['best_cpu_s']:.2f} | {r['median_cpu_s']:.2f} | "
                     f"{r['best_realtime_factor']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--accuracy", action="store_true")
    parser.add_argument("--cost", action="store_true")
    parser.add_argument("--reflection", action="store_true")
    parser.add_argument("--km", type=float, nargs="+", default=[1.0, 10.0, 50.0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--one-pass", type=float, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one_pass is not None:
        print(json.dumps(one_pass(args.one_pass)))
        return
    if args.reflection:
        from pantocat.dynamics.window import reflection_test
        print(json.dumps(reflection_test(), indent=1))
    if args.cost:
        print(cost_tables(*cost(args.km, args.repeats)))
    if args.accuracy or not (args.cost or args.reflection):
        print(accuracy_table(accuracy()))


if __name__ == "__main__":
    main()
