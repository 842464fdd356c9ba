"""The performance table of issue 3: rows (a) to (f), one Markdown table, and docs/performance.md.

(a) full-FE single run, EN 50318 at 300 km/h, dt 0.5 ms, one core;
(b) the same run on a mesh twice as coarse (0.5 m elements), the cheapest model whose
    statistics stay close to the reference (their deviation is printed beside it);
(c) 100 and 1000 geometry-irregular samples of the EN 50318 catenary through the batch engine
    on all cores, end to end (sample checks, worker start-up, set-up, statics, post-processing
    and writing included; the time-stepping share is given beside it);
(d) cost against line length (10, 20, 40 spans) and against the time step;
(e) peak memory added by the batch (proportional set size of this process and its workers,
    less this process's before the batch) during (c);
(f) JIT compilation and cached start-up of a run, in fresh processes.

Realtime factor = simulated seconds / wall seconds: time-stepping wall for (a), (b), (d) (set-up
and JIT excluded, reported in (f)), end-to-end wall for (c). Each row gives the wall time, the
realtime factor and runs per minute.

Run: ``python benchmarks/performance.py [--samples 100 1000] [--write docs/performance.md]``
(the 1000-sample row takes about half an hour on a 2-core laptop).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]

LEVEL1_DROPPER_SIGMA = 3.3e-3
"""Height offset sigma [m] at droppers: SIA level 1 dropper-length deviation."""
LEVEL1_MAST_SIGMA = 1.0e-2
"""Height offset sigma [m] at supports: SIA level 1 mast-height deviation."""


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import numpy
    import scipy

    memory = ""
    try:
        kib = int(Path("/proc/meminfo").read_text().split()[1])
        memory = f", {kib / 2**20:.0f} GiB memory"
    except (OSError, ValueError, IndexError):
        pass
    return (f"{cpu}, {os.cpu_count()} logical cores{memory}, {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, NumPy {numpy.__version__}, "
            f"SciPy {scipy.__version__}, Numba {numba.__version__}")


def stepping(case: object, repeat: int) -> tuple[float, float, object]:
    """Best time-stepping wall time [s] of ``repeat`` runs, simulated time [s], last dataset."""
    from pantocat.dynamics.simulate import integrate, prepare, to_dataset

    prepared = prepare(case)
    integrate(prepared)  # JIT / cache load and warm caches
    walls = []
    for _ in range(repeat):
        prepared = prepare(case)
        rec, wall = integrate(prepared)
        walls.append(wall)
    simulated = prepared.n_steps * prepared.coefficients.dt
    return min(walls), simulated, to_dataset(prepared, rec, min(walls))


class PeakMemory:
    """Peak of the summed proportional set size of this process and all its descendants, less
    this process's at the start (Linux /proc)."""

    def __init__(self, interval: float = 0.1) -> None:
        self.interval = interval
        self.peak_bytes = 0
        self.baseline_bytes = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)

    @staticmethod
    def _rss(pid: int) -> int:
        """Proportional set size [bytes] (shared pages divided among the processes using them)."""
        try:
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    return int(line.split()[1]) * 1024
        except (OSError, ValueError):
            pass
        return 0

    @staticmethod
    def _children(pid: int) -> list[int]:
        out: list[int] = []
        try:
            for task in Path(f"/proc/{pid}/task").iterdir():
                text = (task / "children").read_text().split()
                out.extend(int(c) for c in text)
        except OSError:
            pass
        return out

    def _total(self) -> int:
        todo, seen, total = [os.getpid()], set(), 0
        while todo:
            pid = todo.pop()
            if pid in seen:
                continue
            seen.add(pid)
            total += self._rss(pid)
            todo.extend(self._children(pid))
        return total

    def _poll(self) -> None:
        while not self._stop.is_set():
            self.peak_bytes = max(self.peak_bytes, self._total())
            self._stop.wait(self.interval)

    def __enter__(self) -> PeakMemory:
        self.baseline_bytes = self._total()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak_bytes -= self.baseline_bytes


def irregular_samples(case: object, count: int, seed: int) -> list[object]:
    """``count`` samples with random contact-wire height offsets at every dropper and support.

    Offsets are normal with the SIA level 1 sigmas, interpolated linearly between those
    points; this is a load generator for the benchmark (the statics of mast and dropper
    deviations is issue 5's).
    """
    import numpy as np

    from pantocat.campaign.samples import Sample
    from pantocat.system.build import build_system

    system, _ = build_system(case)
    mesh = system.mesh
    points = np.concatenate([mesh.support_x, mesh.dropper_x])
    sigmas = np.concatenate([np.full(mesh.support_x.size, LEVEL1_MAST_SIGMA),
                             np.full(mesh.dropper_x.size, LEVEL1_DROPPER_SIGMA)])
    order = np.argsort(points)
    points, sigmas = points[order], sigmas[order]
    keep = np.concatenate([[True], np.diff(points) > 1e-9])
    points, sigmas = points[keep], sigmas[keep]
    samples = []
    for i in range(count):
        sample_seed = seed * 1_000_000 + i
        offsets = np.random.default_rng(sample_seed).normal(0.0, sigmas)
        samples.append(Sample(name=f"s{i:04d}", contact_wire_offset=(points, offsets),
                              seed=sample_seed))
    return samples


def batch_row(case: object, count: int, workers: int) -> dict[str, float]:
    from pantocat.campaign.batch import run_batch

    samples = irregular_samples(case, count, seed=count)
    with tempfile.TemporaryDirectory() as tmp, PeakMemory() as memory:
        start = time.perf_counter()
        summary = run_batch(case, samples, Path(tmp) / "batch", workers=workers, signals=False)
        wall = time.perf_counter() - start
    failed = sum(1 for s in summary.samples if s.status != "ok")
    # the seconds each sample integrated (the trimmed pass under the default domain)
    simulated = sum(float(s.statistics["simulated_s"]) for s in summary.samples if s.statistics)
    stepping = sum(float(s.statistics["wall_s"]) for s in summary.samples if s.statistics)
    return {"wall": wall, "simulated": simulated, "peak_gb": memory.peak_bytes / 1e9,
            "failed": failed, "stepping_share": stepping / (wall * workers)}


def startup_rows(case_name: str) -> dict[str, dict[str, float]]:
    """``benchmarks/startup.py`` in fresh processes with an empty, then a filled Numba cache."""
    probe = Path(__file__).with_name("startup.py")
    out: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        for label in ("cold", "warm"):
            start = time.perf_counter()
            done = subprocess.run([sys.executable, str(probe), case_name], env=env,
                                  capture_output=True, text=True, check=True)
            out[label] = json.loads(done.stdout.strip().splitlines()[-1])
            # the probe exits right after its first step is compiled or loaded
            out[label]["process_s"] = time.perf_counter() - start
    return out


def main() -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--samples", type=int, nargs="*", default=[100, 1000])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--write", type=Path, default=None)
    args = parser.parse_args()

    from pantocat.io.case_file import load_case
    from pantocat.model.case import replace
    from pantocat.signals.statistics import contact_force_statistics

    base = replace(load_case("en50318-2002"), **{"run.speed_kmh": 300.0})
    rows: list[tuple[str, str, float, float, float, str]] = []

    def add(label: str, what: str, wall: float, simulated: float, runs: float,
            note: str = "") -> None:
        rows.append((label, what, wall, simulated / wall, runs * 60.0 / wall, note))
        print(f"{label}: {what}: {wall:.2f} s, realtime {simulated / wall:.2f}", flush=True)

    wall_a, sim_a, ds_a = stepping(base, args.repeat)
    n_steps = base.run.n_steps
    add("(a)", f"full FE, element 0.25 m, {n_steps} steps, 1 core", wall_a, sim_a, 1,
        f"{wall_a / n_steps * 1e6:.0f} µs per step")
    coarse = replace(base, **{"run.element_length": 0.5})
    wall_b, sim_b, ds_b = stepping(coarse, args.repeat)
    ref = contact_force_statistics(ds_a, base.statistics).to_dict()
    got = contact_force_statistics(ds_b, coarse.statistics).to_dict()
    keys = ("mean_N", "std_N", "max_N", "min_N", "max_uplift_support_mm")
    worst = max(abs(got[k] / ref[k] - 1.0) for k in keys) * 100.0
    add("(b)", "element 0.5 m (coarser mesh), 1 core", wall_b, sim_b, 1,
        f"statistics within {worst:.2f} % of (a)")

    batch: dict[int, dict[str, float]] = {}
    for count in args.samples:
        batch[count] = batch_row(base, count, args.workers)
        r = batch[count]
        add("(c)", f"{count} geometry-irregular samples, {args.workers} processes, end to end "
            "(statistics written, not signals; the default trimmed domain: realtime factor of "
            "the seconds integrated)",
            r["wall"], r["simulated"], count,
            f"time stepping {100 * r['stepping_share']:.0f} % of the processes' time; "
            f"{r['failed']:.0f} failed; (e) peak memory {r['peak_gb']:.2f} GB")

    for spans in (10, 20, 40):
        case = replace(base, **{
            "catenary.spans": [{**base.catenary.spans[0].model_dump(mode="json"),
                                "repeat": spans}],
            "run.start_position": 120.0, "run.end_position": 420.0,
            "statistics.section": [300.0, 360.0]})
        wall, sim, ds = stepping(case, 1)
        metres = case.run.end_position - case.run.start_position
        add("(d)", f"{spans} spans ({ds.attrs['n_dofs']} DOFs), 300 m pass", wall, sim, 1,
            f"{wall / metres * 1e3:.2f} ms per simulated metre")
    for dt in (0.25e-3, 1.0e-3):
        case = replace(base, **{"run.time_step": dt})
        wall, sim, _ = stepping(case, 1)
        add("(d)", f"time step {dt * 1e3:g} ms (20 spans)", wall, sim, 1,
            f"{wall / case.run.n_steps * 1e6:.0f} µs per step")

    start = startup_rows("en50318-2002")
    cold, warm = start["cold"], start["warm"]
    rows.append(("(f)", "JIT compilation, all kernels (first run after installing)",
                 cold["first_step_s"] - warm["first_step_s"], float("nan"), float("nan"),
                 f"cold process start to first step {cold['process_s']:.2f} s"))
    rows.append(("(f)", "cached start-up: process start to first time step", warm["process_s"],
                 float("nan"), float("nan"),
                 f"interpreter {warm['process_s'] - warm['first_step_s']:.2f} s, imports "
                 f"{warm['import_s']:.2f} s, set-up {warm['setup_s']:.2f} s, cache load "
                 f"{warm['jit_s']:.2f} s"))

    lines = [
        "| row | what | wall [s] | realtime factor | runs per minute | note |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for label, what, wall, rtf, rpm, note in rows:
        rtf_s = "" if rtf != rtf else f"{rtf:.2f}"
        rpm_s = "" if rpm != rpm else f"{rpm:.1f}"
        lines.append(f"| {label} | {what} | {wall:.2f} | {rtf_s} | {rpm_s} | {note} |")
    table = "\n".join(lines)
    text = (f"EN 50318 reference model at 300 km/h, dt {base.run.time_step * 1e3:g} ms, "
            f"{base.run.end_position - base.run.start_position:g} m pass "
            f"({sim_a:.2f} s simulated), unless the row says otherwise.\n\n{table}\n\n"
            f"Machine: {machine()}.\n")
    print(text)
    if args.write is not None:
        sys.path.insert(0, str(Path(__file__).parent))
        import kernel_ab

        ab = kernel_ab.main()
        import campaign  # keep the campaign section, which benchmarks/campaign.py writes

        old = args.write.read_text(encoding="utf-8") if args.write.is_file() else ""
        kept = old[old.find(campaign.BEGIN):] if campaign.BEGIN in old else ""
        args.write.write_text(
            "# Performance\n\n"
            "Generated by `python benchmarks/performance.py --write docs/performance.md`; do "
            "not edit by hand. Realtime factor = simulated seconds / wall seconds: time-stepping "
            "wall for (a), (b) and (d) (set-up and JIT compilation excluded; (f) gives them), "
            "end-to-end wall for (c).\n\n"
            "## Issue 3 table\n\n" + text + "\n"
            "## Optimisations, measured before and after in one process\n\n" + ab + "\n"
            + ("\n" + kept if kept else ""), encoding="utf-8")
    return text


if __name__ == "__main__":
    main()
