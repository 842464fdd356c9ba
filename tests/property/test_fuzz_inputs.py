"""Fuzz the inputs (issue 21, Build): mutated case, campaign and measured-run files give exit 0
with a complete result, or exit 2 with a one-line error and nothing written; never a
traceback, never a partial directory.

Each valid file (the shared small case, a campaign of it, a short synthetic pan-head run and a
measured contact-force file) is mutated the way a hostile user would: a field set to a value of
the wrong type, NaN, inf, a huge or tiny number, a deep nesting or a long list; a field
deleted or an unknown one added; the whole file re-encoded, cut short or spiked with junk
bytes. The command line runs in process (:mod:`cli_inprocess`): ``pantocat check`` for case and
campaign files (what ``run`` and ``campaign`` validate, plus the cost), ``pantocat run`` on
the refused ones (it must refuse them too, leaving no directory) and, in the slow tier, on the
accepted ones that are cheap; ``pantocat monitor shocks`` and ``read_measured`` for measured
files. The default tier runs a bounded, derandomized number of examples (a few seconds; the
onboard run files, whose command draws a figure, only in the slow tier, one such file is in
``tests/unit/test_strict_inputs.py``); the slow tier more, random. Found failures stay as
explicit regression cases (``REGRESSIONS``, and ``@example``).
"""

from __future__ import annotations

import copy
import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shared_case
import tomli_w
from cli_inprocess import Outcome, assert_refused, run_cli
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pantocat.errors import CaseError
from pantocat.io.measured import MAX_MAGNITUDE, read_measured

PANTO = "en50318-2002-pantograph"
NAN, INF = float("nan"), float("inf")

FAST = settings(max_examples=6, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ---- values and mutations ------------------------------------------------------------------

SPECIAL = [True, False, NAN, INF, -INF, 1e308, -1e308, 5e-324, 0, -1, 0.0, 2**63, -(2**70),
           "", "300.0", "nan", "yes", "0x10", [], [1.0, "a"], {}, {"a": 1}]
"""Values every field meets in the fuzz: wrong types, non-finite, huge, tiny, empty."""

VALUES = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**80), max_value=2**80),
    st.text(max_size=6),
    st.lists(st.floats(min_value=-1e4, max_value=1e4), max_size=4),
)

CASE_FIELDS = [
    "schema_version", "base", "title", "catenary.spans.0.length", "catenary.spans.0.repeat",
    "catenary.spans.0.dropper_positions", "catenary.spans.0.dropper_positions.3",
    "run.speed_kmh", "run.start_position", "run.end_position", "run.element_length",
    "run.time_step", "run.contact_stiffness", "run.integrator", "run.output_interval",
    "run.newmark_beta", "statistics.section", "statistics.section.1", "statistics.filter_cutoff",
    "statistics.filter_order", "statistics.filter_zero_phase", "catenary.contact_wire.tension",
    "catenary.contact_wire_count", "catenary.droppers.compression_stiffness_ratio",
    "catenary.stagger", "catenary.pre_sag", "catenary.damping.alpha",
    "train.pantograph_distances", "pantograph.masses", "pantograph.stiffnesses",
    "pantograph.static_force", "pantograph.dampings",
]
"""Dotted paths of the small case to mutate (present or not: missing tables are created)."""

CAMPAIGN: dict[str, Any] = {
    "schema_version": 1, "case": str(shared_case.PATH), "samples": 2, "seed": 7,
    "signals": True, "irregularity": {"kind": "installation", "level": 2},
    "design_points": [{"name": "v250", "speed_kmh": 250.0}, {"name": "v300"}],
    "mean_force_limits": {"minimum": [0.00047, 60.0], "maximum": [0.00097, 70.0]},
}
CAMPAIGN_FIELDS = [
    "schema_version", "case", "samples", "seed", "signals", "irregularity",
    "irregularity.kind", "irregularity.level", "design_points", "design_points.0.name",
    "design_points.0.speed_kmh", "design_points.1.static_force", "design_points.1.track_class",
    "mean_force_limits.minimum", "mean_force_limits.maximum.0", "mean_force_limits",
]


def _set(data: dict[str, Any], path: str, value: Any) -> None:
    """Set (or, with ``value`` is ``_DELETE``, delete) ``path`` in ``data``; pantograph fields
    get the catalog pantograph as their base."""
    if path.startswith("pantograph.") and "pantograph" not in data:
        data["pantograph"] = {"base": PANTO}
    *parents, leaf = path.split(".")
    target: Any = data
    for key in parents:
        if isinstance(target, list):
            if not key.isdigit() or int(key) >= len(target):
                return
            index = int(key)
            target = target[index]
        elif isinstance(target, dict):
            if not isinstance(target.get(key), dict | list):
                target[key] = {}
            target = target[key]
        else:
            return
    if isinstance(target, list):
        if not leaf.isdigit():
            return
        index = int(leaf)
        if index < len(target):
            if value is _DELETE:
                del target[index]
            else:
                target[index] = value
    elif isinstance(target, dict):
        if value is _DELETE:
            target.pop(leaf, None)
        else:
            target[leaf] = value


_DELETE = object()


def _corrupt(draw: Any, text: str, ways: list[str]) -> bytes:
    """``text`` as bytes, broken one of ``ways``: another encoding (UTF-16, or latin-1 with
    non-ASCII characters), junk bytes inserted, cut short, or empty."""
    raw = text.encode("utf-8")
    how = draw(st.sampled_from(ways))
    if how == "utf-16":
        return text.encode("utf-16")
    if how == "latin-1":
        return ("# caténaire née\n" + text).encode("latin-1")
    if how == "junk":
        at = draw(st.integers(0, len(raw)))
        return raw[:at] + draw(st.binary(min_size=1, max_size=8)) + raw[at:]
    if how == "cut":
        return raw[:draw(st.integers(0, len(raw)))]
    return b""


@st.composite
def toml_mutation(draw: st.DrawFn, base: dict[str, Any], fields: list[str]) -> bytes:
    """A mutated TOML file of ``base`` (see the module docstring)."""
    data = copy.deepcopy(base)
    kind = draw(st.sampled_from(["set", "set", "set", "delete", "unknown", "nest", "size",
                                 "bytes"]))
    nested = ""
    if kind == "set":
        for _ in range(draw(st.integers(1, 3))):
            _set(data, draw(st.sampled_from(fields)), draw(VALUES))
    elif kind == "delete":
        _set(data, draw(st.sampled_from(fields)), _DELETE)
    elif kind == "unknown":
        path = draw(st.sampled_from(fields)).rsplit(".", 1)[0]
        _set(data, (path + "." if "." in path else "") + "zz_unknown", draw(VALUES))
    elif kind == "nest":
        depth = draw(st.integers(1, 4000))
        opener, closer = draw(st.sampled_from([("[", "]"), ("{a = ", "}")]))
        inner = "1" if opener.startswith("{") else ""
        nested = f"\nzz_nested = {opener * depth}{inner}{closer * depth}\n"
    elif kind == "size":
        path = draw(st.sampled_from(fields))
        size = draw(st.sampled_from([0, 1, 500, 20000]))
        _set(data, path, [draw(st.floats(0, 100))] * size)
    try:
        text = tomli_w.dumps(data) + nested
    except (TypeError, ValueError):  # not representable in TOML (e.g. a list of mixed tables)
        text = tomli_w.dumps(base) + nested
    if kind == "bytes":
        return _corrupt(draw, text, ["utf-16", "latin-1", "junk", "cut", "empty"])
    return text.encode("utf-8")


# ---- what every outcome must be ------------------------------------------------------------


def _files(directory: Path) -> list[str]:
    return sorted(str(p.relative_to(directory)) for p in directory.rglob("*"))


def assert_clean(outcome: Outcome, accepted: Callable[[Outcome], None]) -> None:
    """Exit 0 and ``accepted(outcome)``, or exit 2 with the one error message."""
    assert outcome.traceback is None, outcome.traceback
    assert outcome.code in (0, 2), (outcome.code, outcome.err)
    if outcome.code == 2:
        assert_refused(outcome)
    else:
        accepted(outcome)


def check_file(raw: bytes, kind: str, *, run_accepted: bool = False) -> Outcome:
    """``pantocat check`` on the file, then ``run``/``campaign`` where check refused it (it
    must refuse too and leave nothing) and, with ``run_accepted``, ``run`` on an accepted
    cheap case (a complete result directory or exit 2 with none)."""
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = directory / f"{kind}.toml"
        path.write_bytes(raw)
        before = _files(directory)
        checked = run_cli("check", path, "--json")

        def valid(outcome: Outcome) -> None:
            data = json.loads(outcome.out)
            assert data["kind"] == kind
            assert all(math.isfinite(data[k]) and data[k] > 0 for k in ("memory_bytes",
                                                                        "time_s"))

        assert_clean(checked, valid)
        assert _files(directory) == before, "check wrote something"
        out = directory / "out"
        if checked.code == 2:
            command = "run" if kind == "case" else "campaign"
            again = run_cli(command, path, "-o", out, "-q", "--workers", "1") if (
                command == "campaign") else run_cli(command, path, "-o", out, "-q")
            assert_clean(again, lambda o: pytest.fail(f"{command} ran what check refused: "
                                                      f"{checked.err}"))
            assert not out.exists(), _files(directory)
        elif run_accepted and kind == "case" and json.loads(checked.out)["time_s"] < 2.0:
            ran = run_cli("run", path, "-o", out, "-q")

            def complete(_: Outcome) -> None:
                assert {"result.nc", "statistics.json", "case.toml", "contact_force.png"} <= set(
                    _files(out)), _files(out)

            assert_clean(ran, complete)
            if ran.code == 2:
                assert not out.exists()
        leftovers = [p for p in _files(directory) if ".partial" in p or p.startswith(".")]
        assert not leftovers, leftovers
        return checked


# ---- case and campaign files ---------------------------------------------------------------

CASE = shared_case.data()
REGRESSIONS: list[tuple[str, dict[str, Any]]] = [
    ("run.start_position", {"value": INF}), ("run.end_position", {"value": 1e308}),
    ("catenary.spans.0.dropper_positions.0", {"value": NAN}),
    ("pantograph.masses", {"value": [NAN, 15.0]}),
    ("pantograph.stiffnesses", {"value": [4200.0, INF]}),
    # 1000 (a 60 km line) ended in a MemoryError once; since issue 18 it runs (the default
    # domain keeps a few spans, no dense dropper columns): one more is outside the range
    ("catenary.spans.0.repeat", {"value": 1001}),
    ("run.speed_kmh", {"value": True}), ("run.time_step", {"value": 1e-6}),
    ("pantograph.stiffnesses", {"value": [1e308, 50.0]}),
    ("run.speed_kmh", {"value": 5e-324}),  # found by this suite: a ZeroDivisionError once
]
"""Issue 21's traceback cases, each a mutation that must end in exit 2."""


@pytest.mark.slow  # the same cases run in the fast tier in tests/unit/test_strict_inputs.py
@pytest.mark.parametrize(("path", "change"), REGRESSIONS, ids=[p for p, _ in REGRESSIONS])
def test_regression_cases_are_refused(path: str, change: dict[str, Any]) -> None:
    data = copy.deepcopy(CASE)
    _set(data, path, change["value"])
    assert check_file(tomli_w.dumps(data).encode(), "case").code == 2


@settings(FAST, max_examples=4)
@given(raw=toml_mutation(CASE, CASE_FIELDS))
@example(raw=b"schema_version = 1\nx = " + b"[" * 3000 + b"]" * 3000)  # RecursionError once
@example(raw=shared_case.TEXT.encode("utf-16"))
def test_mutated_case_files(raw: bytes) -> None:
    check_file(raw, "case")


@FAST
@given(raw=toml_mutation(CAMPAIGN, CAMPAIGN_FIELDS))
@example(raw=tomli_w.dumps({**CAMPAIGN, "mean_force_limits": {"minimum": [1e308, 60.0]}}
                           ).encode())  # passed validation, then failed mid-campaign
def test_mutated_campaign_files(raw: bytes) -> None:
    check_file(raw, "campaign")


@pytest.mark.slow
@SLOW
@given(raw=toml_mutation(CASE, CASE_FIELDS))
def test_mutated_case_files_more_and_run(raw: bytes) -> None:
    check_file(raw, "case", run_accepted=True)


@pytest.mark.slow
@SLOW
@given(raw=toml_mutation(CAMPAIGN, CAMPAIGN_FIELDS))
def test_mutated_campaign_files_more(raw: bytes) -> None:
    check_file(raw, "campaign")


# ---- measured files ------------------------------------------------------------------------

TOKENS = ["nan", "inf", "-inf", "1e308", "-1e308", "1e999", "abc", "", "0x1p3", "1,5",
          "99999999999999999999999", "NaN", "null", "1e16"]


def _measured_text() -> str:
    x = np.arange(0.0, 30.0, 0.5)
    force = 120.0 + 10.0 * np.sin(x)
    return "position,contact_force,height\n" + "".join(
        f"{a:g},{f:.6g},5.3\n" for a, f in zip(x, force, strict=True))


def _pan_head_text() -> str:
    from pantocat.monitoring import synthetic as sy
    from pantocat.monitoring.files import write_run_file

    run = sy.pan_head_run(np.random.default_rng(1), duration_s=1.0, fs=500.0,
                          strip_frequencies_hz=(72.0, 86.0))
    with tempfile.TemporaryDirectory() as tmp:
        return write_run_file(run, Path(tmp) / "run.csv").read_text(encoding="utf-8")


@st.composite
def csv_mutation(draw: st.DrawFn, text: str) -> bytes:
    """A mutated CSV: a cell, the header, the rows, or the bytes."""
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    kind = draw(st.sampled_from(["cell", "cell", "header", "rows", "column", "bytes"]))
    if kind == "cell":
        for _ in range(draw(st.integers(1, 3))):
            row = draw(st.integers(first + 1, len(lines) - 1))
            cells = lines[row].split(",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(TOKENS))
            lines[row] = ",".join(cells)
    elif kind == "header":
        names = lines[first].split(",")
        k = draw(st.integers(0, len(names) - 1))
        names[k] = draw(st.sampled_from(["", "x", names[0], "\"a,b\"", "é"]))
        lines[first] = ",".join(names)
    elif kind == "rows":
        keep = draw(st.integers(0, len(lines) - first))
        lines = lines[:first + keep]
    elif kind == "column":
        k = draw(st.integers(0, len(lines[first].split(",")) - 1))
        lines = lines[:first] + [",".join(c for j, c in enumerate(line.split(",")) if j != k)
                                 for line in lines[first:]]
    text = "\n".join(lines) + "\n"
    if kind == "bytes":
        return _corrupt(draw, text, ["utf-16", "junk", "cut", "empty"])
    return text.encode("utf-8")


MEASURED = _measured_text()


def read_measured_file(raw: bytes) -> None:
    """``read_measured`` gives finite, bounded values on increasing positions, or a CaseError
    of one line."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "measured.csv"
        path.write_bytes(raw)
        try:
            data = read_measured(path)
        except CaseError as exc:
            assert "\n" not in str(exc)
            return
        x = data["position"].values
        assert x.size >= 2 and np.all(np.diff(x) > 0)
        for name in data.data_vars:
            values = data[name].values
            assert np.all(np.isfinite(values)) and np.all(np.abs(values) <= MAX_MAGNITUDE)


@settings(FAST, max_examples=12)
@given(raw=csv_mutation(MEASURED))
@example(raw=MEASURED.replace("120,", "1e308,", 1).encode())  # fba.json full of nulls once
def test_mutated_measured_files(raw: bytes) -> None:
    read_measured_file(raw)


@pytest.mark.slow
@settings(SLOW, max_examples=150)
@given(raw=csv_mutation(MEASURED))
def test_mutated_measured_files_more(raw: bytes) -> None:
    read_measured_file(raw)


def monitor_file(raw: bytes) -> int:
    """``pantocat monitor shocks``: a complete output directory, or exit 2 and none."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.csv"
        path.write_bytes(raw)
        out = Path(tmp) / "out"
        outcome = run_cli("monitor", "shocks", path, "-o", out, "-q")

        def complete(_: Outcome) -> None:
            # pantocat's own marker files (``.pantocat-*``: what --overwrite may replace) aside
            written = {n for n in os.listdir(out) if not n.startswith(".pantocat")}
            assert written == {"shocks.json", "shock_map.png"}, written
            json.loads((out / "shocks.json").read_text(encoding="utf-8"),
                       parse_constant=lambda c: pytest.fail(f"{c} in shocks.json"))

        assert_clean(outcome, complete)
        if outcome.code == 2:
            assert not out.exists()
        return outcome.code


PAN_HEAD = _pan_head_text()


@pytest.mark.slow
@settings(SLOW, max_examples=10)
@given(raw=csv_mutation(PAN_HEAD))
def test_mutated_run_files_more(raw: bytes) -> None:
    monitor_file(raw)
