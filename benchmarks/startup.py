"""Start-up of a run in a fresh process, phase by phase, and the first run's JIT compilation.

Three modes:

- ``python benchmarks/startup.py [CASE]``: the probe of ``benchmarks/performance.py`` row (f):
  one JSON object with ``import_s`` (the modules a run needs), ``setup_s`` (case, mesh, form
  finding, assembly, factorizations, influence columns, initial statics; cold, it includes
  compiling the set-up's kernels), ``jit_s`` (compilation of the time loop, or loading it from
  Numba's cache) and ``first_step_s`` (from this script's first statement to the first time
  step). Run it twice with the same ``NUMBA_CACHE_DIR``: the first (cold) compiles, the second
  (warm) loads the cache.
- ``python benchmarks/startup.py --run CASE``: what ``pantocat run CASE`` does
  (:func:`pantocat.workflows.run_case`), in this process, split into phases, with wall and CPU
  time [s] of each: ``import`` (``pantocat.cli`` and ``pantocat.workflows``), ``case``
  (``load_case``), ``checks`` (output and cost checks), ``domain`` (the trimming rule),
  ``setup`` (``simulate.prepare``: mesh, statics, factorizations, influence columns),
  ``stepping`` (``integrate``), ``dataset`` (``to_dataset``), ``statistics``, ``figure`` and
  ``writing`` (the rest of ``write_run``: ``result.nc``, JSON, TOML); ``jit`` is every Numba
  compilation or cache load, taken out of the phase it happened in. With ``--functions`` it
  adds each compiled function's signatures and exclusive CPU time (callees' compilations
  taken out), and which functions were compiled although a cache entry was expected.
- ``python benchmarks/startup.py --report [--compare SRC] [--write PAGE]``: the tables of
  ``docs/performance.md`` (issue 18, start-up): ``pantocat --help`` and the run's imports by
  package, the cold (empty ``NUMBA_CACHE_DIR``) and cached ``pantocat run`` of
  ``tests/data/small_case.toml`` and ``en50318-2002`` by phase, and the cold run's compilation
  by function. ``--compare SRC`` measures the package at ``SRC`` (e.g. a ``git worktree`` of
  the commit before) too, each measurement alternating between the two (fresh processes,
  interleaved), best and median of ``--rounds``.
- ``python benchmarks/startup.py --ab SRC``: the time loop ``run_steps`` of this tree against
  the one in ``SRC`` (loaded beside it), in one process, interleaved: time per step (wall and
  thread CPU) and whether the contact forces are bit-identical (``benchmarks/kernel_ab.py``'s
  ``compare`` and ``agreement``), on the EN 50318 case with one and two pantographs.
- ``python benchmarks/startup.py --exit-ab``: a cached ``pantocat run`` exiting with and
  without ``gc.freeze()`` (:func:`pantocat.cli.entry_point`), fresh processes, interleaved.

Wall times on a shared machine are upper bounds; CPU time (``time.process_time``) is what to
compare. Run it under ``nice -n 10`` where other jobs share the machine.
"""

from __future__ import annotations

import time

T0 = time.perf_counter()
C0 = time.process_time()

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = (str(ROOT / "tests" / "data" / "small_case.toml"), "en50318-2002")
PHASES = ("interpreter", "import", "case", "checks", "domain", "setup", "jit", "stepping",
          "dataset", "statistics", "figure", "writing", "other")
# third-party packages whose import cost the report lists on their own
PACKAGES = ("numpy", "scipy", "pandas", "pyarrow", "xarray", "numba", "llvmlite", "matplotlib",
            "pydantic", "h5netcdf", "h5py", "plotly", "duckdb")
IMPORTS = {"run": "import pantocat.cli, pantocat.workflows",
           "simulate": "import pantocat.dynamics.simulate, pantocat.io.case_file"}
"""What ``pantocat run`` imports before it runs, and what ``pantocat.simulate`` needs."""
BEGIN = "<!-- startup benchmark: benchmarks/startup.py -->"
END = "<!-- end of startup benchmark -->"


def first_step() -> dict[str, float]:
    """The probe of ``benchmarks/performance.py`` row (f) (see the module docstring)."""
    start = time.perf_counter()
    from pantocat.dynamics import _kernels as kernels
    from pantocat.dynamics import simulate
    from pantocat.io.case_file import load_case

    imported = time.perf_counter()
    case = load_case(sys.argv[1] if len(sys.argv) > 1 else "en50318-2002")
    prepared = simulate.prepare(case)
    ready = time.perf_counter()
    state = simulate._initial_state(prepared)
    work = simulate._workspace(prepared)
    rec = simulate._recorder(prepared)
    kernels.record_sample(rec, prepared.line, prepared.points, prepared.droppers, state, 0)
    kernels.run_steps(prepared.operator, prepared.line, prepared.points, prepared.droppers,
                      prepared.pantograph, state, work, rec, 0, 0)
    compiled = time.perf_counter()
    return {"import_s": imported - start, "setup_s": ready - imported, "jit_s": compiled - ready,
            "first_step_s": compiled - T0}


class PhaseClock:
    """Wall and CPU time per phase, exclusive: a phase entered inside another is taken out of
    it; ``jit`` (Numba's ``Dispatcher.compile``: a compilation or a cache load) likewise, and
    per compiled function with its callees' compilations taken out."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = defaultdict(float)
        self.cpu: dict[str, float] = defaultdict(float)
        self.stack: list[list[Any]] = []  # [phase, wall start, cpu start, child wall, child cpu]
        self.functions: dict[str, dict[str, Any]] = {}
        self.jit_stack: list[list[Any]] = []

    def enter(self, phase: str) -> None:
        self.stack.append([phase, time.perf_counter(), time.process_time(), 0.0, 0.0])

    def leave(self) -> None:
        phase, w0, c0, cw, cc = self.stack.pop()
        dw, dc = time.perf_counter() - w0, time.process_time() - c0
        self.wall[phase] += dw - cw
        self.cpu[phase] += dc - cc
        if self.stack:
            self.stack[-1][3] += dw
            self.stack[-1][4] += dc

    def wrap(self, module: Any, name: str, phase: str) -> None:
        inner = getattr(module, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            self.enter(phase)
            try:
                return inner(*args, **kwargs)
            finally:
                self.leave()

        setattr(module, name, timed)

    def watch_numba(self) -> None:
        """Time every ``Dispatcher.compile`` (first call with a new signature)."""
        from numba.core import dispatcher

        original = dispatcher.Dispatcher.compile
        clock = self

        def compile(disp: Any, sig: Any) -> Any:
            known = len(disp.overloads)
            hits = sum(disp._cache_hits.values())
            clock.enter("jit")
            clock.jit_stack.append([time.process_time(), 0.0])
            try:
                return original(disp, sig)
            finally:
                c0, child = clock.jit_stack.pop()
                spent = time.process_time() - c0
                if clock.jit_stack:
                    clock.jit_stack[-1][1] += spent
                clock.leave()
                if len(disp.overloads) > known:  # not a signature it already had
                    name = disp.py_func.__module__ + "." + disp.py_func.__qualname__
                    entry = clock.functions.setdefault(
                        name, {"signatures": 0, "cpu_s": 0.0, "compiled": 0, "loaded": 0})
                    entry["signatures"] += 1
                    entry["cpu_s"] += spent - child
                    entry["loaded" if sum(disp._cache_hits.values()) > hits else "compiled"] += 1

        dispatcher.Dispatcher.compile = compile  # type: ignore[method-assign]


def run_phases(case: str, functions: bool) -> dict[str, Any]:
    """``pantocat run CASE`` (``run_case``) in this process, by phase (module docstring)."""
    clock = PhaseClock()
    clock.enter("import")
    import pantocat.cli  # noqa: F401  (what `pantocat run` imports before the command runs)
    import pantocat.workflows as workflows
    from pantocat.dynamics import simulate
    from pantocat.io import results

    clock.leave()
    clock.watch_numba()
    for module, name, phase in (
            (workflows, "load_case", "case"), (workflows, "check_output", "checks"),
            (workflows, "check_cost", "checks"), (simulate, "trimmed_domain", "domain"),
            (simulate, "trim_case", "domain"), (simulate, "prepare", "setup"),
            (simulate, "integrate", "stepping"), (simulate, "to_dataset", "dataset"),
            (simulate, "shift_result", "dataset"),
            (workflows, "plausibility_warnings", "statistics"),
            (workflows, "_section_mean", "statistics"),
            (results, "contact_force_statistics", "statistics"),
            (workflows, "_run_figures", "figure"), (workflows, "write_run", "writing")):
        clock.wrap(module, name, phase)
    with tempfile.TemporaryDirectory() as tmp:
        clock.enter("other")
        workflows.run_case(case, Path(tmp) / "out")
        clock.leave()
    out: dict[str, Any] = {
        "wall": dict(clock.wall), "cpu": dict(clock.cpu),
        "script_wall_s": time.perf_counter() - T0, "script_cpu_s": time.process_time() - C0,
        "compiled": sorted(n for n, f in clock.functions.items() if f["compiled"]),
        "loaded": sorted(n for n, f in clock.functions.items() if f["loaded"])}
    if functions:
        out["functions"] = clock.functions
    return out


def _process(src: str | None, args: list[str], env: dict[str, str] | None = None,
             ) -> tuple[float, str, str]:
    """Run ``python ARGS`` in a fresh process with ``src`` first on the path; wall [s], out."""
    env = dict(os.environ if env is None else env)
    if src is not None:
        env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True,
                          check=True, cwd=ROOT)
    return time.perf_counter() - start, done.stdout, done.stderr


def import_packages(src: str | None, code: str) -> dict[str, float]:
    """``python -X importtime -c CODE``: self time [s] summed by package (the ones in
    :data:`PACKAGES`, ``pantocat``, the standard library and the rest as ``other``)."""
    _, _, err = _process(src, ["-X", "importtime", "-c", code])
    by: dict[str, float] = defaultdict(float)
    for line in err.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+\d+ \|( *)(\S+)", line)
        if not m:
            continue
        root = m.group(3).split(".")[0]
        key = root if root in PACKAGES or root == "pantocat" else (
            "stdlib" if root in sys.stdlib_module_names or root.startswith("_") else "other")
        by[key] += int(m.group(1)) / 1e6
    return dict(by)


def report(compare: str | None, rounds: int, cold_rounds: int, runs_too: bool = True) -> str:
    """All the tables (module docstring), this tree against ``compare`` where given."""
    here = str(ROOT / "src")
    trees = [("after", here)] + ([("before", compare)] if compare else [])
    samples: dict[tuple[str, str], list[float]] = defaultdict(list)
    runs: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    imports: dict[tuple[str, str], dict[str, float]] = {}
    caches: dict[tuple[str, str], str] = {}

    def add(key: tuple[str, str], value: float) -> None:
        samples[key].append(value)

    def command_run(src: str) -> float:
        # the real command, Numba's default cache beside the sources (filled by the warm-up)
        with tempfile.TemporaryDirectory() as out:
            env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
            return _process(src, ["-m", "pantocat", "run", CASES[0], "-o", f"{out}/run", "-q"],
                            env)[0]

    for _, src in trees:
        command_run(src)  # warm-up: compiles what the default cache lacks
    for r in range(rounds):
        for label, src in trees if r % 2 == 0 else trees[::-1]:  # interleaved, alternating
            add((label, "python -m pantocat run small_case.toml -q (cached)"), command_run(src))
            add((label, "python -c pass"), _process(src, ["-c", "pass"])[0])
            add((label, "python -c 'import pantocat'"),
                _process(src, ["-c", "import pantocat"])[0])
            add((label, "pantocat --help"), _process(src, ["-m", "pantocat", "--help"])[0])
            for what, code in IMPORTS.items():
                add((label, f"python -c '{code}'"), _process(src, ["-c", code])[0])
                by = import_packages(src, code)  # the least of the rounds, package by package
                old = imports.setdefault((label, what), by)
                for package in set(by) | set(old):
                    old[package] = min(old.get(package, 0.0), by.get(package, 0.0))
            for case in CASES if runs_too else ():
                # the first cold run fills the cache the cached runs of every round read;
                # later cold runs start from an empty one of their own
                warm = caches.setdefault((label, case), tempfile.mkdtemp(prefix="numba-"))
                for state in ("cold", "cached") if r < cold_rounds else ("cached",):
                    cache = warm if state == "cached" or r == 0 else tempfile.mkdtemp(
                        prefix="numba-")
                    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
                    wall, out, _ = _process(src, [__file__, "--run", case, "--functions"], env)
                    if cache != warm:
                        shutil.rmtree(cache, ignore_errors=True)
                    row = json.loads(out.strip().splitlines()[-1])
                    row["wall"]["interpreter"] = wall - row["script_wall_s"]
                    row["process_wall_s"] = wall
                    runs[(label, case, state)].append(row)
                    print(f"{label} {Path(case).stem} {state}: {wall:.2f} s wall, "
                          f"{row['script_cpu_s']:.2f} s CPU", file=sys.stderr, flush=True)

    for cache in caches.values():
        shutil.rmtree(cache, ignore_errors=True)

    def cell(values: list[float]) -> str:
        return f"{min(values):.2f} / {statistics.median(values):.2f}"

    labels = [label for label, _ in trees]
    text = ["Process wall [s], best / median of "
            f"{rounds} fresh processes{' per tree, interleaved' if compare else ''}:\n",
            "| command | " + " | ".join(labels) + " |",
            "| --- |" + " --- |" * len(labels)]
    for what in dict.fromkeys(k[1] for k in samples):
        text.append(f"| `{what}` | " + " | ".join(cell(samples[(lab, what)]) for lab in labels)
                    + " |")
    text += ["", "Import self time [s] by package (`python -X importtime`, wall, the least of "
             f"{rounds} processes package by package) of what a run imports (`run`: "
             f"`{IMPORTS['run']}`) and what `simulate()` imports (`simulate`: "
             f"`{IMPORTS['simulate']}`):\n",
             "| package | " + " | ".join(f"{lab} {w}" for w in IMPORTS for lab in labels) + " |",
             "| --- |" + " --- |" * len(labels) * len(IMPORTS)]
    packages = sorted({p for d in imports.values() for p in d},
                      key=lambda p: -max(d.get(p, 0.0) for d in imports.values()))
    for p in packages:
        text.append(f"| {p} | " + " | ".join(f"{imports[(lab, w)].get(p, 0.0):.3f}"
                                             for w in IMPORTS for lab in labels) + " |")
    text.append("| total | " + " | ".join(f"{sum(imports[(lab, w)].values()):.3f}"
                                          for w in IMPORTS for lab in labels) + " |")
    if not runs_too:
        return "\n".join(text) + "\n"
    for case in CASES:
        name = Path(case).name if case.endswith(".toml") else case
        text += ["", f"`pantocat run {name}` by phase, CPU [s], best / median of fresh "
                 f"processes (cold: an empty Numba cache, {cold_rounds}; cached: {rounds}); "
                 "interpreter and total: wall:\n",
                 "| phase | " + " | ".join(f"{lab} cold | {lab} cached" for lab in labels) + " |",
                 "| --- |" + " --- | --- |" * len(labels)]
        for phase in (*PHASES, "total"):
            cells = []
            for lab in labels:
                for state in ("cold", "cached"):
                    rows = runs[(lab, case, state)]
                    if phase == "total":
                        vals = [r["process_wall_s"] for r in rows]
                    elif phase == "interpreter":
                        vals = [r["wall"].get(phase, 0.0) for r in rows]
                    else:
                        vals = [r["cpu"].get(phase, 0.0) for r in rows]
                    cells.append(cell(vals))
            text.append(f"| {phase} | " + " | ".join(cells) + " |")
        for lab in labels:
            compiled = sorted({f for r in runs[(lab, case, "cached")] for f in r["compiled"]})
            text.append(f"\n{lab}, cached run: functions compiled although cached: "
                        + (", ".join(f"`{f}`" for f in compiled) if compiled else "none") + ".")
    text += ["", "The fastest cold run of `en50318-2002`: compilation by function, CPU [s], exclusive of "
             "the callees' compilations (Numba compiles a callee first, then links and "
             "re-optimises it into each caller), ≥ 0.2 s or more than one signature:\n",
             "| function | " + " | ".join(f"{lab} signatures | {lab} CPU" for lab in labels)
             + " |", "| --- |" + " --- | --- |" * len(labels)]
    # the fastest cold run of each tree (the one least slowed by other jobs)
    funcs = {lab: min(runs[(lab, CASES[1], "cold")], key=lambda r: r["cpu"]["jit"])["functions"]
             for lab in labels}
    names = sorted({n for f in funcs.values() for n in f},
                   key=lambda n: -max(f.get(n, {}).get("cpu_s", 0.0) for f in funcs.values()))
    rest = dict.fromkeys(labels, 0.0)
    for n in names:
        shown = any(f.get(n, {}).get("cpu_s", 0.0) >= 0.2 or f.get(n, {}).get("signatures", 0) > 1
                    for f in funcs.values())
        if not shown:
            for lab in labels:
                rest[lab] += funcs[lab].get(n, {}).get("cpu_s", 0.0)
            continue
        short = n.replace("pantocat.dynamics.", "").replace(".<locals>", "")
        text.append(f"| `{short}` | " + " | ".join(
            f"{funcs[lab][n]['signatures']} | {funcs[lab][n]['cpu_s']:.2f}" if n in funcs[lab]
            else "- | -" for lab in labels) + " |")
    text.append("| the rest | " + " | ".join(f" | {rest[lab]:.2f}" for lab in labels) + " |")
    text.append("| total | " + " | ".join(
        f"{sum(v['signatures'] for v in funcs[lab].values())} | "
        f"{sum(v['cpu_s'] for v in funcs[lab].values()):.2f}" for lab in labels) + " |")
    return "\n".join(text) + "\n"


def loop_ab(before_src: str, rounds: int, steps: int) -> str:
    """The time loop of this tree against the one of ``before_src`` (its ``_kernels.py`` loaded
    beside this one), on the EN 50318 case: time per step interleaved in this process and the
    contact force of both over ``steps`` steps (``benchmarks/kernel_ab.py``'s tables)."""
    import importlib.util

    sys.path.insert(0, str(Path(__file__).parent))
    spec = importlib.util.spec_from_file_location(
        "_kernels_before", Path(before_src) / "pantocat" / "dynamics" / "_kernels.py")
    assert spec is not None and spec.loader is not None
    before = importlib.util.module_from_spec(spec)
    # its kernels cached apart: loaded under another module name, they would leave entries in
    # that tree's own cache that its package cannot load
    import numba

    kept = numba.config.CACHE_DIR
    with tempfile.TemporaryDirectory() as cache:
        numba.config.CACHE_DIR = cache
        try:
            spec.loader.exec_module(before)
        finally:
            numba.config.CACHE_DIR = kept
        tables = _loop_tables(before, rounds, steps)
    return tables


def _loop_tables(before: Any, rounds: int, steps: int) -> str:
    import kernel_ab

    from pantocat.dynamics import _kernels as kernels
    from pantocat.dynamics.simulate import prepare
    from pantocat.io.case_file import load_case

    tables = []
    for name in ("en50318-2002", "en50318-two-pantographs"):
        prepared = prepare(load_case(name))
        variants = {
            f"{name}, before": kernel_ab.Variant(before.run_steps, prepared.operator,
                                                 prepared.line, prepared.droppers),
            f"{name}, after": kernel_ab.Variant(kernels.run_steps, prepared.operator,
                                                prepared.line, prepared.droppers)}
        tables.append(kernel_ab.compare(prepared, variants, "time loop", rounds, steps))
        tables.append(kernel_ab.agreement(prepared, variants, steps))
    return "\n\n".join(tables)


def exit_ab(rounds: int) -> str:
    """A cached ``pantocat run`` of the small case exiting with and without ``gc.freeze()``
    (what :func:`pantocat.cli.entry_point` adds to :func:`pantocat.cli.main`), fresh
    processes, interleaved; process wall [s], best and median."""
    times: dict[str, list[float]] = {"main() then sys.exit": [], "entry_point() (gc.freeze)": []}
    with tempfile.TemporaryDirectory() as out:
        call = (f"main(['run', {CASES[0]!r}, '-o', {out + '/run'!r}, '--overwrite', '-q'])")
        codes = {"main() then sys.exit": f"import sys; from pantocat.cli import main; "
                 f"sys.exit({call})",
                 "entry_point() (gc.freeze)": f"import gc, sys; from pantocat.cli import main; "
                 f"code = {call}; gc.freeze(); sys.exit(code)"}
        _process(None, ["-c", codes["main() then sys.exit"]])  # warm-up: the cache
        for r in range(rounds):
            for name in list(codes) if r % 2 == 0 else list(codes)[::-1]:
                times[name].append(_process(None, ["-c", codes[name]])[0])
    return "\n".join(["| cached `pantocat run small_case.toml`, exit | best [s] | median [s] |",
                      "| --- | --- | --- |"] + [
        f"| {name} | {min(v):.2f} | {statistics.median(v):.2f} |" for name, v in times.items()])


INTRO = """\
`python benchmarks/startup.py --report --compare BEFORE/src` (the run tables, `--rounds 4
--cold-rounds 2`; the import tables, `--imports-only --rounds 6`) and `--ab BEFORE/src`, written
here with `--write docs/performance.md --tables FILE`: fresh processes of `pantocat run`
(`pantocat.workflows.run_case` in a probe that times each phase, wall and CPU; the process
table also times the real command, cached, and `--exit-ab` its exit) for
`tests/data/small_case.toml` and `en50318-2002`, cold (an empty `NUMBA_CACHE_DIR`: a new
user's first run, or CI right after installing) and cached. Every Numba `Dispatcher.compile`
(a compilation or a cache load) is timed and taken out of the phase it happened in (`jit`).
*before* is the package at the commit this work started from (a `git worktree` of it),
*after* this tree; each measurement alternates between the two. The cold runs here take about
50 s of CPU where the Issue 3 table's (f) row read 34.8 s of wall: other jobs shared the two
cores (CPU time grows too when a core's sibling is busy), so only the columns side by side
compare. The run tables were measured before the SIMD lanes of the next section were merged:
they add `_four_chains_lanes`, one more sweep every cold run compiles; the last A/B tables are
against main with them.

Why the first run compiles so long. Compilation is nearly all of it (the `jit` row), and
within it the time loop: `run_steps` itself (its inlined stages typed and optimised as one
function: 44 % of the after column's total in the by-function table) and the kernels
it calls, each compiled on its own first and then linked and optimised again into every
caller (Numba's `CodeLibrary.finalize` re-runs the module passes over the linked callees), so
a kernel three calls deep is optimised four times. The loop picks its solve and its mass
product at run time from the operator's layout, so every variant is compiled although a run
uses one: the solve's partitioned sweep on the one-array factor, on the two scaled copies and
for any half-bandwidth, the unrolled single chain and the generic sweep
(`cholesky_solve_inplace`, `_partitioned_solve`, `_four_chains*`, `_solve_kd5`: 12.6 s, 25 %),
and the mass product's stencils, zero-free rows, ELLPACK rows and full band (`mass_product`,
`_stencil_*`, `band_matvec`, `_band_rows`: 4.8 s, 10 %). Since the 15.2 s of the earlier
measurement the loop gained most of these: multi-point contact, the twin and stitch-wire
layouts (ELLPACK rows, the any-half-bandwidth sweep), the stages, the window's end dashpots,
the one-array factor and the stencil mass product (`git log` of `_kernels.py`).

What this work took out of the cold compilation (84 compiled signatures before, 49 after;
none of it is the loop's arithmetic, and the loop's contact forces stay bit-identical, the
last tables):

- `dropper_columns` assigned each dropper's column to a slice (`values[a:b] = chunk`), which
  compiles Numba's shape-mismatch error message (`ol_raise_with_shape_context` with `str` and
  `repr` of integers, string concatenation: the `numba.cpython.unicode` and `builtins` rows of
  the before column); it copies element by element now.
- `_band_rows` was compiled twice, for `int64` and for `Literal[int](0)` (its callers passed a
  literal `0` as the first row), and both copies were linked into every caller; the callers
  pass `np.int64(0)`.
- `run_steps` counted the pantographs with `points.pantograph.max()`, which compiles NumPy's
  reduction (with `take`) into the loop's module; a plain loop now.

Those compilations summed to about 3.5 s of CPU in the before column, less than the scatter of
a cold run on this shared machine: the totals of the two columns do not resolve it. Nothing is
compiled in a cached run (the tables list which functions were: none), and
`tests/unit/test_startup.py` keeps every kernel of `_kernels.py` on `cache=True`.

Where a cached run's time goes: the imports (`import` row; by package in the import table),
the figure (`figure`: matplotlib's PNG), the result file (`writing`: `result.nc` through
h5netcdf, most of it h5netcdf's per-variable bookkeeping) and the interpreter's exit (in the
`interpreter` row, with its start): its final garbage collection walks every object the
imported modules made. The `pantocat` command now exits through `cli.entry_point`, which
freezes those objects out of the collector (`gc.freeze`) once the command has returned, its
outputs written and closed (`atexit` handlers still run; `main()`, which the tests call
in-process, is unchanged): the exit table (`--exit-ab --rounds 10`, this tree alone; the
`python -m pantocat run` row of the process table compares with *before*, which lacks main's
later changes too).

What `simulate()` imports had grown by
`scipy.interpolate` (with the `scipy.optimize`, `spatial`, `special` and `fft` it pulls in):
every case load imports `pantocat.mechanism.statics`, whose cam spline only a pantograph
linkage uses. It is imported where the spline is built now (the `simulate` columns and the
process table); `python -c "import pantocat"` and `pantocat --help` import no third-party
package, and the test checks both. A `pantocat run` still imports `scipy.signal` (with
`scipy.stats`, `ndimage` and `interpolate`) for the statistics' Butterworth filter, matplotlib
for `contact_force.png` and xarray with pandas and pyarrow for the result: the run uses them.

Measured and not adopted: compiling the internal kernels without their CPython and cfunc
wrappers (`no_cpython_wrapper`, `no_cfunc_wrapper`) changed the cold compilation by less than
the run-to-run scatter (measured on a scratch copy of the kernels, not kept as a script, so
no number is quoted). What would cut the rest:
choosing the solve's and the mass product's variant outside the loop, a loop compiled per
layout (an EN 50318 run would compile one of the five sweeps, out of a quarter of the cold
compilation; the solve belongs to the work on the banded solve), and a low-pass filter that
does not need `scipy.signal`, the biggest single import of a run.
"""


def write_section(path: Path, body: str, intro: str) -> None:
    """Replace (or append) this benchmark's section of ``path``, leaving the rest as it is."""
    sys.path.insert(0, str(Path(__file__).parent))
    from performance import machine

    text = (f"{BEGIN}\n## Issue 18: first-run compilation and start-up\n\n{intro}\n\n{body}\n"
            f"Machine: {machine()}; shared with other jobs while it ran (wall times are upper "
            f"bounds; compare CPU).\n{END}\n")
    old = path.read_text(encoding="utf-8") if path.is_file() else "# Performance\n"
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END) + "\n?", re.S)
    new = pattern.sub(lambda _: text, old) if pattern.search(old) else (
        old.rstrip("\n") + "\n\n" + text)
    path.write_text(new, encoding="utf-8")


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or not argv[0].startswith("--"):
        print(json.dumps(first_step()))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", default=None, help="one run by phase, as JSON (internal)")
    parser.add_argument("--functions", action="store_true", help="with --run: by function")
    parser.add_argument("--report", action="store_true", help="the tables")
    parser.add_argument("--compare", default=None, help="with --report: a src/ to compare")
    parser.add_argument("--ab", default=None,
                        help="time loop A/B against the _kernels.py of this src/ (one process)")
    parser.add_argument("--steps", type=int, default=1000, help="with --ab: steps per run")
    parser.add_argument("--exit-ab", action="store_true",
                        help="a cached run exiting with and without gc.freeze()")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--imports-only", action="store_true",
                        help="with --report: only the process and import tables")
    parser.add_argument("--cold-rounds", type=int, default=2,
                        help="with --report: rounds that also time a cold run (about a minute)")
    parser.add_argument("--write", type=Path, default=None)
    parser.add_argument("--tables", type=Path, default=None,
                        help="with --write: the tables an earlier --report printed (saved)")
    parser.add_argument("--intro", type=Path, default=None,
                        help="with --write: a file with the section's text above the tables")
    args = parser.parse_args(argv)
    if args.run is not None:
        print(json.dumps(run_phases(args.run, args.functions)))
        return
    if args.exit_ab:
        print(exit_ab(args.rounds))
        return
    if args.ab is not None:
        print(loop_ab(args.ab, args.rounds, args.steps))
        return
    if args.tables is not None:  # tables printed by an earlier --report
        body = args.tables.read_text(encoding="utf-8")
    else:
        body = report(args.compare, args.rounds, args.cold_rounds, not args.imports_only)
        print(body)
    if args.write is not None:
        intro = args.intro.read_text(encoding="utf-8").strip() if args.intro else INTRO
        write_section(args.write, body, intro.strip())


if __name__ == "__main__":
    main()
