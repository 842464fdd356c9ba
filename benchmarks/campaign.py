"""Issue 5's campaign benchmark: a geometric-irregularity campaign of the EN 50318 catenary at
300 km/h (``examples/campaigns/en50318-installation-300.toml``, 1000 samples), run end to end
the way ``pantocat campaign`` runs it (local processes, signals stored), with its summary
table (``pantocat campaign-report``).

Run: ``python benchmarks/campaign.py [--samples N] [--workers N] [--write docs/performance.md]``
(1000 samples take about half an hour on a 2-core laptop). ``--write`` replaces the campaign
section of the performance page (the rest is ``benchmarks/performance.py``'s).
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "examples" / "campaigns" / "en50318-installation-300.toml"
BEGIN = "<!-- campaign benchmark: benchmarks/campaign.py -->"
END = "<!-- end of campaign benchmark -->"


def directory_size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def main() -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=None,
                        help="samples (default: the campaign file's, 1000)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--output", type=Path, default=None,
                        help="campaign directory (default: a temporary one, removed)")
    parser.add_argument("--write", type=Path, default=None)
    args = parser.parse_args()

    import pyarrow.parquet as pq

    from pantocat.campaign import (
        STATISTICS_FILE,
        Campaign,
        campaign_report,
        load_campaign,
        point_case,
        run_campaign,
    )
    from pantocat.dynamics.domain import trimmed_domain

    campaign, base = load_campaign(CAMPAIGN)
    if args.samples is not None:
        data = tomllib.loads(CAMPAIGN.read_text(encoding="utf-8"))
        campaign = Campaign.model_validate({**data, "samples": args.samples})
    with tempfile.TemporaryDirectory() as scratch:
        output = args.output or Path(scratch) / "campaign"
        start = time.perf_counter()
        run_campaign(campaign, base, output, workers=args.workers)
        wall = time.perf_counter() - start
        report = campaign_report(output)
        rows = pq.read_table(output / STATISTICS_FILE).to_pylist()
        store_mb = directory_size(output / "signals.zarr") / 1e6
    runs = len(rows)
    stepping = sum(r["wall_s"] for r in rows)
    point = campaign.design_points[0]
    case = point_case(base, point).run
    # the seconds actually integrated: the trimmed pass where the domain rule shortens it
    # (run.domain unset, the default), else the requested one
    domain = trimmed_domain(point_case(base, point))
    end = (min(domain.end_position_m, case.end_position)
           if base.run.domain != "full" and domain.trimmed else case.end_position)
    pass_s = (end - case.start_position) / (case.speed_kmh / 3.6)
    simulated = runs * pass_s
    entry = report[point.name]
    keys = ("S1", "S2", "S3", "Min3", "Max3", "M3", "Mnom")
    summary = "\n".join([
        "| design point | samples | failed | " + " | ".join(keys)
        + " | Fm [N] | Fm - 3σ, min [N] |",
        "| --- " * (len(keys) + 5) + "|",
        f"| {point.name} | {entry['samples']} | {entry['failed']} | "
        + " | ".join(f"{entry[k]:.4f}" for k in keys)
        + f" | {entry['Fm_N']['mean']:.1f} | {entry['Fm_minus_3sigma_N']['min']:.1f} |"])
    from performance import machine  # the same machine line as the issue 3 table

    text = (
        f"{BEGIN}\n## Issue 5: Monte Carlo campaign\n\n"
        f"`pantocat campaign {CAMPAIGN.relative_to(ROOT)}`: {campaign.samples} EN 50318 "
        f"catenaries with SIA's level-{campaign.irregularity.level} installation errors "
        f"(plus the nominal run), {case.speed_kmh:g} km/h, dt {case.time_step * 1e3:g} ms, "
        f"{case.end_position - case.start_position:g} m pass ({pass_s:.2f} s integrated per run: "
        f"{domain.reason}), {args.workers} local processes, "
        "end to end (installation errors, statics, time stepping, statistics, rows and signals "
        "written).\n\n"
        "| runs | wall [s] | runs per minute | realtime factor | per run, in its process [s] "
        "| signal store [MB] |\n| --- | --- | --- | --- | --- | --- |\n"
        f"| {runs} | {wall:.1f} | {runs * 60 / wall:.1f} | {simulated / wall:.2f} | "
        f"{stepping / runs:.2f} | {store_mb:.0f} |\n\n"
        f"Summary table (`pantocat campaign-report`; S1, S2 in N, the rest σ/Fm):\n\n"
        f"{summary}\n\nMachine: {machine()}.\n{END}\n")
    print(text)
    if args.write is not None:
        write_section(args.write, text)
    return text


def write_section(path: Path, section: str) -> None:
    """Replace (or append) the campaign section of ``path``."""
    old = path.read_text(encoding="utf-8") if path.is_file() else "# Performance\n"
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END) + "\n?", re.S)
    new = pattern.sub(lambda _: section, old) if pattern.search(old) else (
        old.rstrip("\n") + "\n\n" + section)
    path.write_text(new, encoding="utf-8")


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    main()
