"""The moving window (issue 18 item 2) against the full model: statistics, cost per metre, memory.

``--accuracy`` (default) runs each acceptance case with ``run.domain = "full"`` and ``"window"``
(:mod:`pantocat.dynamics.window`) and prints a Markdown table of the relative differences of
the statistics (mean, σ, max and min of the filtered force, uplift at the supports; every
pantograph of the train) against the full model, with the window's spans and the thread CPU
time of each whole run (statics and output included).

``--cost`` runs passes over 1, 10 and 50 km of a repeated EN 50318 line (the catalog line with
``repeat`` raised, 300 km/h, from 240 m to 240 m before the end, statistics over the last two
spans before that) with the window, each in a subprocess after a short warm-up pass (Numba's
cache loaded), and prints the thread CPU time per
simulated metre, the stepping's realtime factor and the peak resident memory (``ru_maxrss``);
then EN 50318 (20 spans) at 300 km/h full and windowed, interleaved, best of ``--repeats``.

``--force-window B A`` runs ``--accuracy`` with B spans behind and A ahead and the damping rule
off (what a refused case would give); ``--cases`` picks catalog names.

``--reflection`` prints the end dashpot's reflection on a plain wire
(:func:`pantocat.dynamics.window.reflection_test`). ``--sizes B A [B A ...]`` compares windows
of B spans behind and A ahead with the full model on EN 50318 extended to 36 spans at 250 km/h
(statistics 1200-1320 m, far from the line's ends, so that every window really moves).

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
from pantocat.dynamics import window
from pantocat.dynamics.window import reflection_test
from pantocat.model.catenary import Wire
from pantocat.model.pantograph import Pantograph
from pantocat.signals.statistics import contact_force_statistics

FIELDS = ("mean_N", "std_N", "max_N", "min_N", "max_uplift_support_mm")
_LONG_OVERLAP: dict[str, object] = {  # EN 50318's span 40 times, the overlap in the middle
    "catenary.spans": [{"length": 60.0, "repeat": 40, "dropper_positions": [
        5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0]}],
    "catenary.overlap.first_support": 20, "run.start_position": 240.0,
    "run.end_position": 2100.0, "statistics.section": [1140.0, 1440.0]}
_LONG_PLAIN = {k: v for k, v in _LONG_OVERLAP.items() if not k.startswith("catenary.overlap")}
_VERY_LONG = {  # EN 50318's span 80 times (one 4.8 km tension section), statistics near the end
    "catenary.spans": [{"length": 60.0, "repeat": 80, "dropper_positions": [
        5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0]}], "run.start_position": 240.0,
    "run.end_position": 4500.0, "statistics.section": [4140.0, 4440.0]}
CASES = (
    ("en50318-2002", {"run.speed_kmh": 250.0}, "EN 50318, 250 km/h"),
    ("en50318-2002", {"run.speed_kmh": 300.0}, "EN 50318, 300 km/h"),
    ("benchmark-55m", {}, "benchmark-55m, 320 km/h"),
    ("fokstua-s20c1", {}, "Fokstua, WBL88, 130 km/h"),
    ("fokstua-s20c1", {"pantograph": "wbl85"}, "Fokstua, WBL85, 130 km/h"),
    ("en50318-two-pantographs", {}, "two pantographs 200 m apart, 320 km/h"),
    ("en50318-overlap", {"run.speed_kmh": 250.0}, "three-span overlap, 250 km/h"),
    ("en50318-overlap", {}, "three-span overlap, 300 km/h"),
    ("en50318-overlap", {"run.speed_kmh": 250.0, "statistics.section": [600.0, 780.0]},
     "overlap, 250 km/h, section 600-780 m (the overlap)"),
    ("en50318-overlap", {"statistics.section": [600.0, 780.0]},
     "overlap, 300 km/h, section 600-780 m (the overlap)"),
    ("en50318-overlap", {**_LONG_OVERLAP, "run.speed_kmh": 250.0},
     "40 spans, overlap 1200-1380 m, 250 km/h"),
    ("en50318-overlap", {**_LONG_OVERLAP, "run.speed_kmh": 300.0},
     "40 spans, overlap 1200-1380 m, 300 km/h"),
    ("en50318-2002", {**_LONG_PLAIN, "run.speed_kmh": 250.0}, "40 spans, no overlap, 250 km/h"),
    ("en50318-2002", {**_LONG_PLAIN, "run.speed_kmh": 300.0}, "40 spans, no overlap, 300 km/h"),
    *(("en50318-2002", {**_VERY_LONG, "run.speed_kmh": v}, f"80 spans, no overlap, {v:g} km/h")
      for v in (200.0, 250.0, 300.0)),
)


def _case(name: str, changes: dict[str, object]) -> pantocat.Case:
    case = pantocat.load_case(name)
    if "pantograph" in changes:  # a catalog pantograph in place of the case's
        panto = Pantograph.model_validate(get(str(changes["pantograph"]), "pantograph").data)
        changes = {**{k: v for k, v in changes.items() if k != "pantograph"},
                   "pantograph": panto.model_dump()}
    return pantocat.replace(case, changes) if changes else case


def accuracy(force: list[int] | None = None, names: list[str] | None = None
             ) -> list[dict[str, object]]:
    """Full against window on every acceptance case (``force``: spans behind and ahead, and
    the damping rule switched off, to see what a refused window would give)."""
    rows = []
    if force is not None:
        window.MIN_RETURN_DECAY = 0.0
    for name, changes, label in CASES:
        if names and name not in names and label not in names:
            continue
        case = _case(name, changes)
        out = {}
        for domain in ("full", "window"):
            more: dict[str, object] = {} if force is None or domain == "full" else {
                "run.window": {"spans_behind": force[0], "spans_ahead": force[1]}}
            variant = pantocat.replace(case, {"run.domain": domain, **more})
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
                     "spans": (f"{attrs['window_spans']} (≤ {attrs['window_spans_most']})"
                               if attrs.get("window_spans_most", 0) > attrs.get("window_spans", 0)
                               else attrs.get("window_spans", "-")),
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
    """One windowed pass (run in a subprocess by :func:`cost`), after a short one that loads
    the compiled kernels from Numba's cache (a once-per-process cost of about 1 s)."""
    warm = long_case(1.0)
    pantocat.simulate(pantocat.replace(warm, {"run.end_position": 400.0,
                                              "statistics.section": [300.0, 400.0]}))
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
             "stepping per metre [ms/m] | stepping realtime factor | peak RSS [MB] |",
             "|---|---|---|---|---|---|---|---|"]
    for p in passes:
        lines.append(f"| {p['km']:g} km | {p['metres']:.0f} | {p['shifts']} | {p['cpu_s']:.1f} | "
                     f"{p['cpu_ms_per_m']:.2f} | {p['stepping_s'] / p['metres'] * 1e3:.2f} | "
                     f"{p['realtime_factor']:.1f} | {p['peak_rss_mb']:.0f} |")
    lines += ["", "| EN 50318, 300 km/h | best thread CPU, whole run [s] | median [s] | "
              "best stepping realtime factor |", "|---|---|---|---|"]
    for r in realtime:
        lines.append(f"| {r['domain']} | {r['best_cpu_s']:.2f} | {r['median_cpu_s']:.2f} | "
                     f"{r['best_realtime_factor']:.1f} |")
    return "\n".join(lines)


def reflection_table() -> str:
    """The end dashpot's reflection on a plain wire, against an anchored end."""
    lines = ["| wire | end | pulse σ [m] | ~frequency [Hz] | reflected energy | amplitude |",
             "|---|---|---|---|---|---|"]
    cw = pantocat.load_case("en50318-2002").catenary.contact_wire
    string = Wire(tension=cw.tension, mass_per_length=cw.mass_per_length, bending_stiffness=0.0)
    rows = [("EN 50318 contact wire (EI 195 N m²)", cw, end, width)
            for width in (1.0, 2.0, 5.0) for end in ("dashpot", "fixed")]
    rows.append(("the same, no bending (a string)", string, "dashpot", 2.0))
    for label, wire, end, width in rows:
        r = reflection_test(wire=wire, end=end, pulse_width_m=width)
        lines.append(f"| {label} | {end} | {width:g} | {r['frequency_hz']:.1f} | "
                     f"{r['energy_ratio']:.2e} | {r['reflection']:.2e} |")
    return "\n".join(lines)


def long_en50318(speed_kmh: float = 250.0, spans: int = 36) -> pantocat.Case:
    """EN 50318 on ``spans`` spans, the run from 240 m to 1500 m, statistics 1200-1320 m."""
    case = pantocat.load_case("en50318-2002")
    span = case.catenary.spans[0].model_dump(mode="json")
    return pantocat.replace(case, {"catenary.spans": [{**span, "repeat": spans}],
                                   "run.speed_kmh": speed_kmh, "run.end_position": 1500.0,
                                   "statistics.section": [1200.0, 1320.0]})


def sizes(pairs: list[int]) -> list[dict[str, object]]:
    """Window sizes (spans behind, ahead) against the full model on :func:`long_en50318`."""
    case = long_en50318()
    full = contact_force_statistics(
        pantocat.simulate(pantocat.replace(case, {"run.domain": "full"})), case.statistics)
    rows = []
    for behind, ahead in zip(pairs[0::2], pairs[1::2], strict=True):
        variant = pantocat.replace(case, {"run.domain": "window", "run.window": {
            "spans_behind": behind, "spans_ahead": ahead}})
        t0 = time.thread_time()
        win = contact_force_statistics(pantocat.simulate(variant), case.statistics)
        cpu = time.thread_time() - t0
        rows.append({"behind": behind, "ahead": ahead, "cpu_s": cpu, **{
            f: abs(getattr(win, f) - getattr(full, f)) / abs(getattr(full, f)) * 100.0
            for f in FIELDS}})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def sizes_table(rows: list[dict[str, object]]) -> str:
    lines = ["| behind | ahead | mean | σ | max | min | uplift | thread CPU [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diffs = " | ".join(f"{float(r[f]):.3f} %" for f in FIELDS)  # type: ignore[arg-type]
        lines.append(f"| {r['behind']} | {r['ahead']} | {diffs} | {float(r['cpu_s']):.1f} |")  # type: ignore[arg-type]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--accuracy", action="store_true")
    parser.add_argument("--cost", action="store_true")
    parser.add_argument("--reflection", action="store_true")
    parser.add_argument("--force-window", type=int, nargs=2, default=None,
                        help="--accuracy with this window (behind, ahead), the damping rule off")
    parser.add_argument("--cases", nargs="+", default=None, help="--accuracy on these only "
                        "(catalog names or row labels)")
    parser.add_argument("--no-overlap-reach", action="store_true",
                        help="--accuracy with the window never holding an overlap whole")
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help="spans behind and ahead, in pairs (e.g. 2 2 3 3 3 4)")
    parser.add_argument("--km", type=float, nargs="+", default=[1.0, 10.0, 50.0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--one-pass", type=float, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one_pass is not None:
        print(json.dumps(one_pass(args.one_pass)))
        return
    if args.reflection:
        print(reflection_table())
    if args.sizes:
        print(sizes_table(sizes(args.sizes)))
    if args.cost:
        print(cost_tables(*cost(args.km, args.repeats)))
    if args.no_overlap_reach:  # what the window gives through an overlap without the reach
        window.overlap_reach = lambda case: []
    if args.accuracy or not (args.cost or args.reflection or args.sizes):
        print(accuracy_table(accuracy(args.force_window, args.cases)))


if __name__ == "__main__":
    main()
