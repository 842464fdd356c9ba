"""Start-up cost (issue 18): what the light paths import, the kernels' disk cache, and the
command's exit.

``pantocat --help`` and the light commands import ``pantocat.cli`` only; a simulation imports
the kernels, the case loader and the pipeline, but not the modules only other paths use (a
pantograph linkage's cam spline, the statistics' filter, the figures). Measured costs:
``benchmarks/startup.py`` (docs/performance.md, "Issue 18: first-run compilation and start-up").
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from pantocat import cli

KERNELS = Path(__file__).parents[2] / "src" / "pantocat" / "dynamics" / "_kernels.py"

HEAVY = ("numpy", "scipy", "pandas", "xarray", "numba", "matplotlib", "pydantic", "pyarrow",
         "h5py", "plotly", "duckdb")
"""Third-party packages ``pantocat --help`` must not import (each costs 0.1-1 s)."""

NOT_FOR_A_SIMULATION = ("scipy.interpolate", "scipy.optimize", "scipy.signal", "scipy.stats",
                        "matplotlib", "plotly", "duckdb", "numba.cuda")
"""Modules importing the simulation pipeline must not pull in: other paths use them (the
statistics import scipy.signal when they filter, the figures matplotlib when they draw)."""

PROBE = """
import json, sys
import pantocat.cli
cli = sorted(sys.modules)
from pantocat.dynamics import simulate
from pantocat.io.case_file import load_case
print(json.dumps({"cli": cli, "simulation": sorted(sys.modules)}))
"""


def test_cli_and_simulation_imports_stay_light() -> None:
    # one fresh interpreter for both checks (about 1.5 s: the simulation's own imports)
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          check=True)
    modules = json.loads(done.stdout.strip().splitlines()[-1])
    cli = {name.split(".")[0] for name in modules["cli"]}
    assert not cli & set(HEAVY), sorted(cli & set(HEAVY))
    simulation = set(modules["simulation"])
    assert {"numba", "numpy", "pantocat.dynamics._kernels"} <= simulation  # the probe ran
    pulled = [m for m in NOT_FOR_A_SIMULATION if m in simulation]
    assert not pulled, pulled


def _njit_kernels(tree: ast.Module) -> dict[str, bool]:
    """Each module-level ``@njit`` function of ``tree``: whether it has ``cache=True``."""
    found: dict[str, bool] = {}
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        for deco in node.decorator_list:
            target = deco.func if isinstance(deco, ast.Call) else deco
            if isinstance(target, ast.Name) and target.id == "njit":
                found[node.name] = isinstance(deco, ast.Call) and any(
                    k.arg == "cache" and isinstance(k.value, ast.Constant)
                    and k.value.value is True for k in deco.keywords)
    return found


def test_every_kernel_is_cached_on_disk() -> None:
    # a kernel without cache=True is compiled again in every process (seconds per run)
    kernels = _njit_kernels(ast.parse(KERNELS.read_text(encoding="utf-8")))
    assert len(kernels) > 30  # the parse found the module's kernels
    uncached = [name for name, cached in kernels.items() if not cached]
    assert not uncached, uncached


def test_the_cache_check_sees_an_uncached_kernel() -> None:
    tree = ast.parse("@njit(cache=True)\ndef a(): pass\n@njit\ndef b(): pass\n"
                     "@njit(fastmath=True)\ndef c(): pass\n@njit(cache=False)\ndef d(): pass\n")
    assert _njit_kernels(tree) == {"a": True, "b": False, "c": False, "d": False}


def test_entry_point_exits_with_mains_code_after_freezing_the_collector(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # gc.freeze is replaced: frozen for real, this test process's objects would never be collected
    frozen: list[bool] = []
    monkeypatch.setattr(cli.gc, "freeze", lambda: frozen.append(True))
    monkeypatch.setattr(sys, "argv", ["pantocat"])  # no command: help, exit code 2
    with pytest.raises(SystemExit) as exit_info:
        cli.entry_point()
    assert exit_info.value.code == 2
    assert frozen == [True]
