"""Issue 18's GPU benchmark: the 1000-sample EN 50318 installation campaign at 300 km/h
(``examples/campaigns/en50318-installation-300.toml``) end to end on one GPU, the way
``pantocat campaign FILE --backend gpu`` runs it: every sample's statics and preparation on the
CPU (``--workers`` processes), the design point's samples stepped together on the GPU, the rows
and signals written; then the same samples' rows compared with a few CPU runs.

Run on a machine with a CUDA GPU and ``pip install -e ".[gpu,campaign]"``::

    python benchmarks/gpu_ensemble.py [--samples N] [--workers N] [--check N]

It prints the card, the wall times (total, the GPU's stepping, the CPU side) and
the largest difference of a statistic between the GPU rows and the CPU runs of the first
``--check`` samples. Without a usable GPU it says so and exits (status 0): no number is made
up. No number from it is in the docs yet (no GPU was at hand when the backend was written).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "examples" / "campaigns" / "en50318-installation-300.toml"
STATISTICS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
              "max_uplift_support_mm")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=None,
                        help="samples (default: the campaign file's, 1000)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="processes preparing the samples (default: all cores)")
    parser.add_argument("--check", type=int, default=3,
                        help="samples also run on the CPU and compared (default 3)")
    parser.add_argument("--output", type=Path, default=None,
                        help="campaign directory (default: a temporary one, removed)")
    parser.add_argument("--campaign", type=Path, default=CAMPAIGN,
                        help="another campaign file (a smoke test of this script)")
    parser.add_argument("--simulator", action="store_true",
                        help="allow NUMBA_ENABLE_CUDASIM=1 (a smoke test on a tiny campaign)")
    args = parser.parse_args()

    if os.environ.get("NUMBA_ENABLE_CUDASIM") == "1" and not args.simulator:
        print("NUMBA_ENABLE_CUDASIM=1: the simulator is far too slow for this benchmark; unset it")
        return 0
    try:
        from numba import cuda
        available = bool(cuda.is_available())
    except Exception as exc:  # no numba.cuda, or a broken driver
        print(f"no usable CUDA GPU here ({type(exc).__name__}: {exc}); nothing measured")
        return 0
    if not available and not args.simulator:
        print("no usable CUDA GPU here (numba.cuda.is_available() is False); nothing measured")
        return 0

    import pandas as pd

    from pantocat.campaign import Campaign, load_campaign, run_campaign
    from pantocat.dynamics.gpu import GpuEnsemble

    if args.simulator:
        card = "Numba's CUDA simulator (a smoke test: no timing meaning)"
    else:
        device = cuda.get_current_device()
        card = device.name.decode() if isinstance(device.name, bytes) else str(device.name)
    campaign, base = load_campaign(args.campaign)
    if args.samples is not None:
        data = tomllib.loads(args.campaign.read_text(encoding="utf-8"))
        campaign = Campaign.model_validate({**data, "samples": args.samples})

    stepper = GpuEnsemble()
    with tempfile.TemporaryDirectory() as scratch:
        output = args.output or Path(scratch) / "gpu"
        start = time.perf_counter()
        run_campaign(campaign, base, output, workers=args.workers, stepper=stepper)
        total = time.perf_counter() - start
        rows = pd.read_parquet(output / "statistics.parquet")
        check = Campaign.model_validate({**campaign.model_dump(mode="json"),
                                         "samples": max(1, args.check), "signals": False})
        cpu_dir = Path(scratch) / "cpu"
        start = time.perf_counter()
        run_campaign(check, base, cpu_dir, workers=args.workers)
        cpu_total = time.perf_counter() - start
        cpu_rows = pd.read_parquet(cpu_dir / "statistics.parquet")
    merged = rows.merge(cpu_rows, on=["design_point", "sample"], suffixes=("_gpu", "_cpu"))
    worst = max(float((merged[f"{k}_gpu"] - merged[f"{k}_cpu"]).abs().max()) for k in STATISTICS)
    n_runs = len(rows)
    failed = int(rows["error"].notna().sum())
    print(f"card: {card}; CPU cores: {os.cpu_count()}, workers {args.workers}")
    print(f"runs: {n_runs} ({campaign.samples} samples + nominal per design point), "
          f"failed: {failed}")
    print(f"total {total:.1f} s = GPU stepping {stepper.stepping_s:.1f} s (kernels, "
          f"{stepper.batches} batch(es)) + the CPU side (statics, preparation, packing, rows, "
          f"signals) {total - stepper.stepping_s:.1f} s")
    print(f"CPU backend, {len(cpu_rows)} runs: {cpu_total:.1f} s "
          f"({cpu_total / len(cpu_rows):.2f} s per run with {args.workers} workers)")
    print(f"largest GPU - CPU difference of {', '.join(STATISTICS)} over {len(merged)} runs: "
          f"{worst:.3g} (N or mm)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
