"""Full model against the trimmed domain (issue 18 item 1): statistics and cost.

For EN 50318 (one pantograph), two pantographs 200 m apart and the three-span overlap, at
200, 250, 300 and 350 km/h, runs each case with ``run.domain = "full"`` and ``"trimmed"``
(:func:`pantocat.dynamics.domain.trimmed_domain`) and prints a Markdown table of the kept spans,
the largest relative difference of the statistics (mean, σ, statistical max and min, max and min
of the filtered force, uplift at the supports; every pantograph of the train) and the wall times
of the time stepping. The table of docs/numerics.md "Speed-aware domain" is this script's output.

``--probe`` instead runs EN 50318 at 300 km/h on hand-picked kept spans (fewer than the rule
keeps, to see what each margin buys).

``--stitch`` runs ``fokstua-s20c1`` (stitch wires at every inner support): with its own run
(only the pass is shortened there, its section reaches the line's last spans) and on a
mid-line run (300-1000 m, section 500-800 m) at 250 and 300 km/h, full against trimmed, and
trimmed without the stitch-wire stub spans at the cut ends (what the stubs buy).

``--realtime`` measures the realtime factor of EN 50318 at 300 km/h, full against trimmed, in
one process, interleaved: the time stepping only (the compiled loop over every step, the
statics and the recorder set up before), thread CPU time (a shared machine's waiting left out),
one core (run it with ``NUMBA_NUM_THREADS=1``; the loop is serial anyway). The factor is the
full pass's simulated time over the CPU time of the stepping, for both models (the trimmed one
answers the same question in a shorter pass).

Run: ``python benchmarks/domain_trim.py [--speeds 200 250 300 350] [--out table.md] [--probe]
[--stitch] [--realtime [--rounds 5]]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

import pantocat
from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.domain import DomainReport, shift_result, trim_case, trimmed_domain
from pantocat.dynamics.simulate import (
    PreparedRun,
    _initial_state,
    _recorder,
    _workspace,
    prepare,
)
from pantocat.model.case import Case
from pantocat.signals.statistics import contact_force_statistics

CASES = ("en50318-2002", "en50318-two-pantographs", "en50318-overlap")
FIELDS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
          "max_uplift_support_mm")


MID_LINE = {"run.start_position": 300.0, "run.end_position": 1000.0,
            "statistics.section": [500.0, 800.0]}
"""The mid-line run of ``--stitch`` on fokstua-s20c1 (so that both ends can be cut)."""


def _worst(full: list, trim: list) -> tuple[float, str]:
    worst, worst_field = 0.0, ""
    for a_stats, b_stats in zip(full, trim, strict=True):
        for field in FIELDS:
            a, b = getattr(a_stats, field), getattr(b_stats, field)
            rel = abs(b - a) / max(abs(a), 1e-12) * 100.0
            if rel > worst:
                worst, worst_field = rel, field
    return worst, worst_field


def without_stubs(report: DomainReport) -> DomainReport:
    """``report`` without the stitch-wire stub spans at its cut ends."""
    length = report.length_m - report.stub_before_m - report.stub_after_m
    return dataclasses.replace(report, offset_m=report.first_support_m, length_m=length,
                               cost_fraction=report.cost_fraction * length / report.length_m,
                               stub_before_m=0.0, stub_after_m=0.0)


def compare(name: str, speed_kmh: float, changes: dict[str, object] | None = None,
            label: str | None = None, stubs: bool = False) -> list[dict[str, object]]:
    """Run one case full and trimmed; the differences of its statistics (and with ``stubs``
    also trimmed without the stitch-wire stubs)."""
    case = pantocat.replace(pantocat.load_case(name), {"run.speed_kmh": speed_kmh,
                                                        **(changes or {})})
    report = trimmed_domain(case)
    n_panto = len(case.train.pantograph_distances)
    results = {}
    for domain in ("full", "trimmed"):
        variant = pantocat.replace(case, {"run.domain": domain})
        start = time.perf_counter()
        ds = pantocat.simulate(variant)
        wall = time.perf_counter() - start
        stats = [contact_force_statistics(ds, case.statistics, pantograph=k)
                 for k in range(n_panto)]
        results[domain] = (stats, wall, float(ds.attrs["wall_s"]))
    rows = [_row(label or name, speed_kmh, case, report, results["full"], results["trimmed"])]
    if stubs and (report.stub_before_m or report.stub_after_m):
        bare = without_stubs(report)
        ds = shift_result(pantocat.simulate(trim_case(case, bare)), bare)
        stats = [contact_force_statistics(ds, case.statistics, pantograph=k)
                 for k in range(n_panto)]
        rows.append(_row(f"{label or name}, no stitch stubs", speed_kmh, case, bare,
                         results["full"], (stats, 0.0, float(ds.attrs["wall_s"]))))
    return rows


def _row(name: str, speed_kmh: float, case: Case, report: DomainReport, full: tuple,
         trimmed: tuple) -> dict[str, object]:
    worst, worst_field = _worst(full[0], trimmed[0])
    results = {"full": full, "trimmed": trimmed}
    return {"case": name, "speed_kmh": speed_kmh, "kept": report.spans_kept,
            "total": report.spans_total, "first": report.first_span, "last": report.last_span,
            "end": report.end_position_m, "end_full": case.run.end_position,
            "cost_fraction": report.cost_fraction, "worst_pct": worst, "worst_field": worst_field,
            "sigma_full": results["full"][0][-1].std_N, "sigma_trim": results["trimmed"][0][-1].std_N,
            "step_full_s": results["full"][2], "step_trim_s": results["trimmed"][2]}


PROBES = ((1, 16, "the rule (3 spans behind the start, 960 m ahead)"),
          (2, 15, "issue's probe: 2 spans each side (120-900 m)"),
          (2, 16, "2 spans behind the start (120 m), 960 m ahead"),
          (1, 15, "2 spans past the section (900 m)"),
          (1, 14, "1 span past the section (840 m)"),
          (3, 16, "1 span behind the start (180 m)"))


def probe(speed_kmh: float = 300.0) -> str:
    """EN 50318: the statistics with hand-picked kept spans against the full model."""
    case = pantocat.replace(pantocat.load_case("en50318-2002"), {"run.speed_kmh": speed_kmh})
    full = contact_force_statistics(pantocat.simulate(case), case.statistics)
    rule = trimmed_domain(case)
    lines = [f"EN 50318 at {speed_kmh:g} km/h, pass ending at {rule.end_position_m:.1f} m; "
             "relative differences to the full model [%]:", "",
             "| kept spans | range [m] | what | mean | σ | stat. max | stat. min | uplift |",
             "|---|---|---|---|---|---|---|---|"]
    for first, last, what in PROBES:
        report = dataclasses.replace(rule, first_span=first, last_span=last,
                                     offset_m=60.0 * first, length_m=60.0 * (last - first))
        ds = shift_result(pantocat.simulate(trim_case(case, report)), report)
        s = contact_force_statistics(ds, case.statistics)
        diffs = [(getattr(s, f) - getattr(full, f)) / getattr(full, f) * 100.0
                 for f in ("mean_N", "std_N", "stat_max_N", "stat_min_N",
                           "max_uplift_support_mm")]
        lines.append(f"| {first}-{last - 1} | {60 * first}-{60 * last} | {what} | "
                     + " | ".join(f"{d:+.1e}" for d in diffs) + " |")
        print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


def table(rows: list[dict[str, object]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| case | km/h | spans kept (of) | pass end [m] (full) | est. cost | worst diff "
             "[%] (statistic) | σ full / trimmed [N] (last pantograph) | stepping full / "
             "trimmed [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['speed_kmh']:g} | {r['kept']} ({r['total']}; spans "
            f"{r['first']}-{int(r['last']) - 1}) | {r['end']:.1f} ({r['end_full']:g}) | "
            f"{r['cost_fraction']:.2f} | {r['worst_pct']:.2e} ({r['worst_field']}) | "
            f"{r['sigma_full']:.4f} / {r['sigma_trim']:.4f} | {r['step_full_s']:.2f} / "
            f"{r['step_trim_s']:.2f} |")
    return "\n".join(lines) + "\n"


def _stepping_cpu_s(prepared: PreparedRun) -> float:
    """Thread CPU time [s] of the compiled loop over every step of ``prepared``."""
    state, work, rec = _initial_state(prepared), _workspace(prepared), _recorder(prepared)
    args = (prepared.operator, prepared.line, prepared.points, prepared.droppers,
            prepared.pantograph, state, work, rec)
    kernels.run_steps(*args, 0, 0)  # compilation or cache load, outside the timing
    start = time.thread_time()
    kernels.run_steps(*args, 0, prepared.n_steps)
    return time.thread_time() - start


def realtime(rounds: int = 5, speed_kmh: float = 300.0) -> str:
    """EN 50318: realtime factor of the full and the trimmed model, interleaved."""
    case = pantocat.replace(pantocat.load_case("en50318-2002"), {"run.speed_kmh": speed_kmh})
    report = trimmed_domain(case)
    runs = {"full (20 spans)": prepare(case),
            f"trimmed ({report.spans_kept} spans)": prepare(trim_case(case, report))}
    pass_s = (case.run.end_position - case.run.start_position) / case.run.speed
    times: dict[str, list[float]] = {name: [] for name in runs}
    for prepared in runs.values():
        _stepping_cpu_s(prepared)  # warm-up
    for _ in range(rounds):
        for name, prepared in runs.items():
            times[name].append(_stepping_cpu_s(prepared))
            print(name, f"{times[name][-1]:.3f} s", flush=True)
    lines = [f"EN 50318 at {speed_kmh:g} km/h, pass {pass_s:.2f} s; time stepping, thread CPU "
             f"time, {rounds} rounds interleaved:", "",
             "| model | steps | µs/step (best) | CPU [s] best / median | realtime factor best "
             "/ median |", "|---|---|---|---|---|"]
    for name, prepared in runs.items():
        best, median = min(times[name]), statistics.median(times[name])
        lines.append(f"| {name} | {prepared.n_steps} | {best / prepared.n_steps * 1e6:.0f} | "
                     f"{best:.2f} / {median:.2f} | {pass_s / best:.2f} / {pass_s / median:.2f} |")
    return "\n".join(lines) + "\n\n" + whole_runs(case, rounds, pass_s)


def whole_runs(case: Case, rounds: int, pass_s: float) -> str:
    """The three domains end to end: ``pantocat.simulate`` of the case with ``run.domain`` =
    full, trimmed (the default) and window, thread CPU time of the whole call (statics,
    factorization, the window's shifts, the result dataset; compilation excluded by a warm-up),
    interleaved."""
    cases = {domain: pantocat.replace(case, {"run.domain": domain})
             for domain in ("full", "trimmed", "window")}
    times: dict[str, list[float]] = {name: [] for name in cases}
    for c in cases.values():
        pantocat.simulate(c)  # warm-up: compilation or cache load
    for _ in range(rounds):
        for name, c in cases.items():
            start = time.thread_time()
            pantocat.simulate(c)
            times[name].append(time.thread_time() - start)
            print(name, f"{times[name][-1]:.3f} s (whole run)", flush=True)
    lines = [f"Whole runs (`pantocat.simulate`, set-up and output included), thread CPU time, "
             f"{rounds} rounds interleaved; realtime factor = the requested pass "
             f"({pass_s:.2f} s) over the CPU time:", "",
             "| run.domain | CPU [s] best / median | realtime factor best / median |",
             "|---|---|---|"]
    for name in cases:
        best, median = min(times[name]), statistics.median(times[name])
        lines.append(f"| {name} | {best:.2f} / {median:.2f} | {pass_s / best:.2f} / "
                     f"{pass_s / median:.2f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", type=float, nargs="+", default=[200.0, 250.0, 300.0, 350.0])
    parser.add_argument("--cases", nargs="+", default=list(CASES))
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    parser.add_argument("--probe", action="store_true",
                        help="only the hand-picked kept ranges on EN 50318 at 300 km/h")
    parser.add_argument("--stitch", action="store_true",
                        help="only fokstua-s20c1 (stitch wires), its own run and mid-line")
    parser.add_argument("--realtime", action="store_true",
                        help="only the realtime factor of EN 50318 at 300 km/h")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of --realtime")
    args = parser.parse_args()
    if args.realtime or args.stitch:
        if args.realtime:
            text = realtime(args.rounds)
        else:
            rows = []
            for speed in (250.0, 300.0):
                rows += compare("fokstua-s20c1", speed)
                rows += compare("fokstua-s20c1", speed, MID_LINE, "fokstua-s20c1 mid-line",
                                stubs=True)
                print(table(rows[-2:]), flush=True)
            text = table(rows)
        print(text)
        if args.out is not None:
            args.out.write_text(text, encoding="utf-8")
        return
    if args.probe:
        text = probe()
        print(text)
        if args.out is not None:
            args.out.write_text(text, encoding="utf-8")
        return
    rows = []
    for name in args.cases:
        for speed in args.speeds:
            rows += compare(name, speed)
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    text = table(rows)
    print(text)
    if args.out is not None:
        args.out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
