"""Command-line interface. Each command is one call into the API; errors in the input exit with 2.

Exit codes: 0 success, 1 a validation that ran but failed, 2 bad input (case file, arguments,
result file).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import re
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from pantocat import __version__
from pantocat.errors import CaseError, CaseErrors, OutputError, PantocatError, ResultFileError

DEFAULT_CASE = "en50318-2002"


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "handler"):
        parser.print_help()
        return 2
    try:
        with _signals_as_exit():
            _check_not_an_input(args)
            return int(args.handler(args))
    except SystemExit as exc:  # SIGTERM (or SIGHUP): every atomic output was cleaned up
        if isinstance(exc.code, int) and exc.code > 128:
            print(f"terminated by signal {exc.code - 128}: nothing was written",
                  file=sys.stderr)
        raise
    except CaseErrors as exc:
        print("error: the case is not valid:", file=sys.stderr)
        for err in exc.errors:
            print(f"  {_as_flags(err)}", file=sys.stderr)
        return 2
    except CaseError as exc:
        print(f"error: {_as_flags(exc)}", file=sys.stderr)
        return 2
    except ResultFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except PantocatError as exc:  # pragma: no cover - other deliberate errors
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:  # an optional dependency (pantocat[campaign] ...)
        from pantocat.errors import OPTIONAL_DEPENDENCIES, MissingDependencyError

        root = (exc.name or "").split(".")[0]
        if root not in OPTIONAL_DEPENDENCIES:
            raise
        print(f"error: {MissingDependencyError(root, OPTIONAL_DEPENDENCIES[root], 'this command')}",
              file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        return 130
    except OSError as exc:  # a file-system fault outside an atomic writer: one line, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


def entry_point() -> None:
    """The ``pantocat`` command (and ``python -m pantocat``): :func:`main` on ``sys.argv``, then
    exit with its code.

    Before exiting, the objects of the imported modules are frozen out of the garbage collector
    (:func:`gc.freeze`): the interpreter's final collection would otherwise walk every object
    NumPy, SciPy, xarray, matplotlib and Numba created, about 0.4 s of a cached ``pantocat run``
    (``benchmarks/startup.py``; docs/performance.md). Only when the command has returned: the
    outputs are written and closed by then, and ``atexit`` handlers still run. Not in
    :func:`main`, which the tests call in-process many times.
    """
    code = main()
    gc.freeze()
    sys.exit(code)


@contextmanager
def _signals_as_exit() -> Any:
    """SIGTERM and SIGHUP raise SystemExit(128 + signal) while a command runs, so that its
    atomic outputs are removed as on any error and the exit code is the signal's."""
    def handler(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    if threading.current_thread() is not threading.main_thread():  # only it may set handlers
        yield
        return
    signals = [signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


_NOT_INPUTS = frozenset({"output", "handler", "store", "work"})


def _check_not_an_input(args: argparse.Namespace) -> None:
    """Refuse an output that is one of the command's inputs, or holds one when ``--overwrite``
    would replace it: no command writes over its own input (issue 21)."""
    output = getattr(args, "output", None)
    if not isinstance(output, str | Path):
        return
    target = Path(output).resolve()
    replaced = bool(getattr(args, "overwrite", False))  # only then is a directory replaced
    for name, value in vars(args).items():
        if name in _NOT_INPUTS:
            continue
        for item in value if isinstance(value, list) else [value]:
            if not isinstance(item, str | Path) or not str(item) or not Path(item).exists():
                continue
            source = Path(item).resolve()
            if source == target or (replaced and target in source.parents):
                raise CaseError("output", str(output), "must not be or hold an input of the command "
                                f"({item} is {'it' if source == target else 'inside it'}): "
                                "choose another output")


FLAGS = {"output": "-o/--output", "overwrite": "--overwrite", "resume": "--resume",
         "workers": "--workers", "scheduler": "--scheduler", "local_cluster": "--local-cluster",
         "scheduler/local_cluster": "--scheduler/--local-cluster", "samples_file": "--samples",
         "speeds": "--speeds", "start/end": "--from/--to", "step": "--step", "force": "--force",
         "fmin/fmax": "--fmin/--fmax", "points": "--points", "speed_kmh": "--speed",
         "cutoff_hz": "--cutoff", "section": "--section", "cutoffs": "--cutoffs",
         "harmonics": "--harmonics", "window/max_lag": "--window/--max-lag",
         "bands": "--bands", "bands_m": "--bands", "segment_m": "--segment-m",
         "thresholds": "--thresholds", "window_s": "--window-s",
         "nominal_diameter_m": "--diameter", "vmax_kmh": "--vmax", "resolution_hz": "--resolution",
         "band_hz": "--band", "tolerance_m": "--tolerance", "scale": "--scale",
         "columns": "--columns", "wheel_circumference_m": "--wheel-circumference",
         "wheel_revolutions": "--wheel-revolutions", "section_m": "--section-m",
         "static_force_N": "--static-force", "model": "--model", "runs": "--runs",
         "levels": "--levels", "roof_height_m": "--roof-height",
         "mean_force_N": "--mean-force", "pantograph": "--pantograph", "stagger_m": "--stagger",
         "n_modes": "--modes", "currents": "--currents", "current_a": "--current",
         "traction": "--traction", "bin_m": "--bin-m", "store": "--store",
         "kpi": "--kpi", "from_kp": "--from-kp", "to_kp": "--to-kp", "from_date": "--from-date",
         "to_date": "--to-date", "date": "--date", "kp_bin_m": "--kp-bin-m",
         "limit": "--limit", "days": "--days", "length_km": "--length-km",
         "port": "--port", "token": "--token", "sample_every": "--sample-every",
         "max_memory": "--max-memory", "max_time": "--max-time", "no_limits": "--no-limits",
         "backend": "--backend"}
"""The library's parameter names (in its errors) and this interface's flags for them."""


def _as_flags(error: CaseError) -> CaseError:
    """``error`` with the library's parameter names spelled as this interface's flags: the
    field (``output`` -> ``-o/--output``, ``speeds[1].name`` -> ``--speeds[1].name``) and the
    parameters quoted in its text (```overwrite``` -> ``--overwrite``)."""
    head, sep, rest = error.field.partition("[")
    field = FLAGS.get(head, head) + sep + rest if head in FLAGS else error.field
    allowed = re.sub(r"`(\w+)`", lambda m: FLAGS.get(m.group(1), m.group(1)), error.allowed)
    return CaseError(field, error.value, allowed)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pantocat", description="Pantograph-catenary dynamic interaction simulation.")
    parser.add_argument("--version", action="version", version=f"pantocat {__version__}")
    sub = parser.add_subparsers(title="commands")

    run = sub.add_parser("run", help="simulate a case and write its result directory")
    run.add_argument("case", nargs="?", default=DEFAULT_CASE,
                     help=f"case file (TOML) or catalog case name (default: {DEFAULT_CASE})")
    run.add_argument("-o", "--output", required=True, type=Path, help="result directory")
    run.add_argument("--overwrite", action="store_true", help="replace an existing directory")
    run.add_argument("--speed", type=float, default=None, metavar="KMH",
                     help="run at this train speed [km/h] instead of the case's")
    run.add_argument("--pantograph", default=None, metavar="NAME",
                     help="use this pantograph (catalog name, or a case file whose pantograph "
                          "to take) instead of the case's")
    _common(run)
    _limit_options(run)
    run.set_defaults(handler=_cmd_run)

    validate = sub.add_parser("validate", help="validate against a standard's reference model")
    validate.add_argument("standard", choices=["en50318"], help="the standard")
    validate.add_argument("--speed", type=int, choices=[250, 300], action="append",
                          help="speed in km/h (repeatable; default both)")
    _common(validate)
    validate.set_defaults(handler=_cmd_validate)

    cat = sub.add_parser("catalog", help="list or show built-in catenaries, pantographs, cases")
    def catalog_help(_: argparse.Namespace) -> int:
        cat.print_help()
        return 2

    cat.set_defaults(handler=catalog_help)
    cat_sub = cat.add_subparsers(title="catalog commands")
    cat_list = cat_sub.add_parser("list", help="list the entries")
    cat_list.add_argument("--json", action="store_true", help="print JSON")
    cat_list.set_defaults(handler=_cmd_catalog_list)
    cat_show = cat_sub.add_parser("show", help="show one entry with its sources and assumptions")
    cat_show.add_argument("name")
    cat_show.set_defaults(handler=_cmd_catalog_show)

    el = sub.add_parser("elasticity", help="static elasticity (uplift per unit force) along the line")
    el.add_argument("case", nargs="?", default=DEFAULT_CASE, help="case file or catalog case")
    el.add_argument("--force", type=float, default=None,
                    help="static upward force [N] (default: the pantograph's static force)")
    el.add_argument("--from", dest="start", type=float, default=None,
                    help="first position [m] (default: start of the evaluated section)")
    el.add_argument("--to", dest="end", type=float, default=None,
                    help="last position [m] (default: end of the evaluated section)")
    el.add_argument("--step", type=float, default=0.5, help="position step [m] (default 0.5)")
    el.add_argument("-o", "--output", type=Path, default=None,
                    help="directory for elasticity.csv and elasticity.png")
    el.add_argument("--overwrite", action="store_true", help="replace an existing directory")
    _common(el)
    el.set_defaults(handler=_cmd_elasticity)

    frf = sub.add_parser(
        "pantograph-response",
        help="frequency response (receptance) and natural frequencies of a pantograph",
        description="Receptance H(f) = [-w^2 M + i w C + K]^-1 of the pantograph on its base "
        "(SIA eq 11): printed natural frequencies and resonance peaks at the head; with -o, "
        "pantograph_response.csv (every mass's response to a force on the head) and a plot.")
    frf.add_argument("pantograph", nargs="?", default=DEFAULT_CASE,
                     help="catalog pantograph, or a case file / catalog case (its pantograph)")
    frf.add_argument("--fmin", type=float, default=0.1, help="lowest frequency [Hz] (0.1)")
    frf.add_argument("--fmax", type=float, default=50.0, help="highest frequency [Hz] (50)")
    frf.add_argument("--points", type=int, default=2000,
                     help="frequencies, log-spaced (2000)")
    frf.add_argument("-o", "--output", type=Path, default=None,
                     help="directory for pantograph_response.csv and .png")
    frf.add_argument("--overwrite", action="store_true", help="replace an existing directory")
    _common(frf)
    frf.set_defaults(handler=_cmd_pantograph_response)

    batch = sub.add_parser(
        "batch", help="run samples of a case that share its catenary matrices, on all cores",
        description="Run samples of CASE (other speeds, pantographs, contact-wire offsets...) that "
        "share its catenary matrices, streaming each one's statistics and signals to the output "
        "directory as it finishes. Exit code 1 if a sample failed.")
    batch.add_argument("case", nargs="?", default=DEFAULT_CASE,
                       help=f"case file (TOML) or catalog case name (default: {DEFAULT_CASE})")
    source = batch.add_mutually_exclusive_group(required=True)
    source.add_argument("--samples", type=Path, help="samples file (TOML, schema_version = 1)")
    source.add_argument("--speeds", help="comma-separated speeds in km/h, one sample each "
                        "(named v250, v300, ...)")
    batch.add_argument("-o", "--output", required=True, type=Path, help="batch directory")
    batch.add_argument("--workers", type=int, default=None,
                       help="worker processes (default: all cores; 1 runs in this process)")
    batch.add_argument("--no-signals", action="store_true",
                       help="write each sample's statistics only, not its signals (result.nc)")
    batch.add_argument("--overwrite", action="store_true", help="replace an existing directory")
    _common(batch)
    _limit_options(batch)
    batch.set_defaults(handler=_cmd_batch)

    camp = sub.add_parser(
        "campaign", help="run a Monte Carlo campaign of irregular lines (campaign file, TOML)",
        description="Run every sample of every design point of CAMPAIGN (and each design "
        "point's nominal run), streaming one statistics row per sample into OUTDIR/parts; "
        "--resume continues an interrupted campaign. Exit code 1 if a sample failed.")
    camp.add_argument("campaign", type=Path, help="campaign file (TOML, schema_version = 1)")
    camp.add_argument("-o", "--output", required=True, type=Path, help="campaign directory")
    camp.add_argument("--workers", type=int, default=None,
                      help="worker processes (default: all cores; 1 runs in this process)")
    camp.add_argument("--resume", action="store_true",
                      help="continue the campaign in OUTDIR without recomputing finished samples")
    _backend_option(camp)
    where = camp.add_mutually_exclusive_group()
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="run the samples on this Dask scheduler's workers (they must see "
                            "OUTDIR)")
    where.add_argument("--local-cluster", type=int, default=None, metavar="N",
                       help="start a Dask cluster of N worker processes here and run on it")
    _common(camp)
    _limit_options(camp)
    camp.set_defaults(handler=_cmd_campaign)

    report = sub.add_parser("campaign-report", help="the criteria S1 ... Mnom of a campaign "
                            "(Vo Van 2014 §4.1) per design point")
    report.add_argument("directory", type=Path, help="campaign directory")
    _common(report)
    report.set_defaults(handler=_cmd_campaign_report)
    _analyze_parser(sub)
    _check_parser(sub)
    _monitor_parser(sub)
    twin_kinds = _twin_parser(sub)
    _twin_train_force_parser(twin_kinds)
    _twin_train_wear_parser(twin_kinds)

    rep = sub.add_parser(
        "report", help="one HTML page (offline) of a result or campaign directory",
        description="Write DIR/report.html (or -o FILE): the statistics table with the EN 50318 "
        "ranges and criteria, interactive plots, the case and its catalog caveats; for a "
        "campaign the criteria per design point, histograms and the design-point scatter. "
        "Works offline, with plotly's JavaScript written once beside the page "
        "(--standalone: embedded in it). --figures also writes the same figures as PNG and SVG "
        "into DIR/figures.")
    rep.add_argument("directory", type=Path, help="result or campaign directory")
    rep.add_argument("-o", "--output", type=Path, default=None,
                     help="HTML file (default DIR/report.html)")
    rep.add_argument("--figures", action="store_true",
                     help="also write the figures as PNG and SVG into DIR/figures")
    rep.add_argument("--standalone", action="store_true",
                     help="embed plotly's JavaScript (4.8 MB) in the page instead of writing "
                     "it once beside the page")
    _common(rep)
    rep.set_defaults(handler=_cmd_report)
    return parser


def _monitor_parser(sub: Any) -> None:
    mon = sub.add_parser(
        "monitor", help="asset-health KPIs of measured runs (wheel flats, corrugation, shocks, "
        "collector strip modes; issue 15)",
        description="Asset-health KPIs of onboard measured runs (SIA chapters 2-5). A RUN is a "
        ".csv, .parquet or .h5 file, one row per sample (docs/monitoring.md: columns, units, invalid "
        "tokens, metadata). Each writes OUTDIR/<kpi>.json and a figure; nothing on bad input.")
    kinds = mon.add_subparsers(dest="kpi", required=True, metavar="KPI")

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--columns", default=None, metavar="NAME=COLUMN,...",
                       help="pantocat name = file column (time, position, speed, "
                       "axle_box_acceleration, head_acceleration_front, head_acceleration_rear, "
                       "lower_arm_angle, current)")
        p.add_argument("--scale", default=None, metavar="NAME=FACTOR,...",
                       help="factor to SI per column (speed=0.2777778 for km/h, "
                       "axle_box_acceleration=9.81 for g)")
        p.add_argument("-o", "--output", required=True, type=Path, help="output directory")
        p.add_argument("--overwrite", action="store_true", help="replace an existing directory")
        _common(p)

    wheel = kinds.add_parser("wheel-flats", help="wheel circumference, flats and polygonisation "
                             "from the axle-box acceleration (SIA §4.3, power cepstrum)")
    wheel.add_argument("run", help="run file (.csv / .parquet / .h5)")
    wheel.add_argument("--window-s", type=float, default=13.0,
                       help="cepstrum window [s of travel] (13, SIA §4.3)")
    wheel.add_argument("--diameter", type=float, default=None, metavar="M",
                       help="nominal wheel diameter [m] for the orders when no flat is found")
    wheel.add_argument("--vmax", type=float, default=None, metavar="KMH",
                       help="vehicle maximum speed [km/h] for the out-of-roundness limit")
    common(wheel)
    wheel.set_defaults(handler=_cmd_monitor)

    corr = kinds.add_parser("corrugation", help="rail corrugation band RMS along the KP and "
                            "isolated defects (SIA §5.3)")
    corr.add_argument("run", help="run file (.csv / .parquet / .h5)")
    corr.add_argument("--bands", default=None, metavar="LO-HI,...",
                      help="wavelength bands [mm] (10-30,30-100,100-300,300-1000), or 'seed' "
                      "for the SIA §5.4 octave bands")
    corr.add_argument("--segment-m", type=float, default=1.0, help="KP segment [m] (1)")
    corr.add_argument("--wheel-circumference", default="auto", metavar="M|auto|off",
                      help="remove the wheel-periodic content (a flat's impacts) of this "
                      "circumference [m] before the band RMS; 'auto' (default): run wheel-flats "
                      "on the same run first and use its circumference if it finds a flat; "
                      "'off': remove nothing")
    corr.add_argument("--wheel-revolutions", type=int, default=24, metavar="N",
                      help="revolutions of the sliding wheel-synchronous average (24)")
    common(corr)
    corr.set_defaults(handler=_cmd_monitor)

    shocks = kinds.add_parser("shocks", help="pan-head shocks by KP and category, recurrence "
                              "and trend over passages (SIA §2.1.4.3)")
    shocks.add_argument("runs", nargs="+", help="run files in passage order")
    shocks.add_argument("--thresholds", default=None, metavar="A,B,C,D",
                        help="category 1-4 lower bounds of the peak |a| [m/s²] (10,20,30,40)")
    shocks.add_argument("--tolerance", type=float, default=5.0, metavar="M",
                        help="shocks this close [m] over passages are one location (5)")
    common(shocks)
    shocks.set_defaults(handler=_cmd_monitor)

    strips = kinds.add_parser("strip-modes", help="collector strip natural frequencies from "
                              "the pan-head accelerations (SIA §3.3.2)")
    strips.add_argument("run", help="run file (.csv / .parquet / .h5)")
    strips.add_argument("--resolution", type=float, default=0.25, metavar="HZ",
                        help="frequency resolution [Hz] (0.25)")
    common(strips)
    strips.set_defaults(handler=_cmd_monitor)
    _monitor_strip_wear_parser(kinds, common)
    _monitor_contact_force_parser(kinds, common)
    _monitor_wire_height_parser(kinds)
    _monitor_wire_wear_parser(kinds, common)
    _monitor_store_parser(kinds)


def _float_list(text: str, option: str) -> list[float]:
    """``a,b,c`` of an option as floats."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise CaseError(option, text, "comma-separated numbers") from None
    if not values:
        raise CaseError(option, text, "at least one number")
    return values


def _int_list(text: str, option: str) -> list[int]:
    """``a,b,c`` of an option as integers."""
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise CaseError(option, text, "comma-separated integers") from None


def _twin_parser(sub: Any) -> Any:
    twin = sub.add_parser(
        "twin", help="train the digital twin's estimators on simulation campaigns (issue 16)",
        description="Train the model-based KPI estimators (SIA §2.3.1.3-2.3.1.4) on pantocat "
        "campaigns over speeds and installation levels; the trained model is a JSON file that "
        "`pantocat monitor contact-force` / `wire-wear` apply to measured runs.")
    return twin.add_subparsers(dest="twin_kind", required=True, metavar="ESTIMATOR")


def _training_options(p: argparse.ArgumentParser) -> None:
    """The training design and the ensemble engine's options."""
    p.add_argument("case", help="case file (TOML) or catalog case name: the catenary and "
                   "pantograph trained for, its statistics section the one cut into sections")
    p.add_argument("-o", "--output", required=True, type=Path, help="model file (.json)")
    p.add_argument("--speeds", default="60,80,100,120,140,160,180,200,220", metavar="KMH,...",
                   help="training speeds [km/h] (SIA §2.3.1.3: 60-220 every 20)")
    p.add_argument("--levels", default="0,1,2,3", metavar="L,...",
                   help="installation levels (0 the nominal catenary, 1-3 SIA's)")
    p.add_argument("--runs", type=int, default=10, help="runs per speed and level 1-3 (10)")
    p.add_argument("--seed", type=int, default=0, help="root seed of the campaigns (0)")
    p.add_argument("--section-m", type=float, default=100.0, metavar="M",
                   help="KP section of the training rows and the estimates [m] (100)")
    p.add_argument("--work", type=Path, default=None, metavar="DIR",
                   help="training campaigns' directory (default: <model>-training beside it)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all cores; 1 runs in this process)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted training in --work")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="run on this Dask scheduler's workers (they must see --work)")
    where.add_argument("--local-cluster", type=int, default=None, metavar="N",
                       help="start a Dask cluster of N worker processes here and run on it")
    p.add_argument("--overwrite", action="store_true", help="replace an existing model file")
    _common(p)


def _twin_train_force_parser(kinds: Any) -> None:
    force = kinds.add_parser(
        "train-force", help="contact force from collector accelerations (SIA §2.3.1.3, Fig 18)",
        description="Simulate CASE over speeds x installation levels x runs, cut each run into "
        "KP sections, and fit sigma of the 20 Hz contact force to sigma of the front and rear "
        "strip accelerations (below 20 Hz, 20-200 Hz); the mean force is the uplift law fitted "
        "to the simulations. Writes the model file and <model>-training.png.")
    _training_options(force)
    force.set_defaults(handler=_cmd_twin_train_force)


def _cmd_twin_train_force(args: argparse.Namespace) -> int:
    from pantocat.io.case_file import load_case
    from pantocat.twin.force import train_force

    case = load_case(args.case)
    speeds = _float_list(args.speeds, "--speeds")
    levels = _int_list(args.levels, "--levels")
    with _progress(args.quiet, "training runs", unit="run") as progress:
        data = train_force(case, args.output, case_name=args.case, speeds_kmh=speeds,
                           levels=levels, runs=args.runs, seed=args.seed,
                           section_m=args.section_m, work=args.work, workers=args.workers,
                           scheduler=args.scheduler, local_cluster=args.local_cluster,
                           resume=args.resume, overwrite=args.overwrite, progress=progress)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        acc = data["accuracy"]
        low, high = data["std_relative_interval"]
        print(f"trained on {acc['rows']} sections of {acc['runs']} runs; feature set "
              f"'{acc['feature_set']}'")
        print(f"sigma: cross-validated RMS relative error {acc['std_relative_error_rms']:.1%}, "
              f"R2 {acc['std_r2']:.3f}, 95 % interval {low:+.1%} / {high:+.1%}")
        print(f"mean force: residual RMS {acc['mean_residual_rms_N']:.2f} N")
        print(f"written: {data['model']} (figure {data['figure']})")
    return 0


def _monitor_contact_force_parser(kinds: Any, common: Any) -> None:
    force = kinds.add_parser(
        "contact-force", help="contact force per KP section from the pan-head accelerations "
        "and a trained model (SIA §2.3.1.3)",
        description="Estimate Fm, sigma, Fm +/- 3 sigma and the EN 50367 checks per KP section "
        "from the front/rear strip accelerations with a model of `pantocat twin train-force`.")
    force.add_argument("run", help="run file (.csv / .parquet / .h5)")
    force.add_argument("--model", required=True, type=Path, help="force model (.json)")
    force.add_argument("--section-m", type=float, default=None, metavar="M",
                       help="KP section [m] (default: the model's, 100)")
    force.add_argument("--static-force", type=float, default=None, metavar="N",
                       help="the pantograph's static force as serviced [N] (default: the "
                       "training case's)")
    common(force)
    force.set_defaults(handler=_cmd_monitor_contact_force)


def _cmd_monitor_contact_force(args: argparse.Namespace) -> int:
    from pantocat.twin.force import monitor_contact_force

    with _progress(args.quiet, "monitor contact-force", unit="stage") as progress:
        progress(0, 1)
        data = monitor_contact_force(
            args.run, args.output, model=args.model, section_m=args.section_m,
            static_force_N=args.static_force,
            columns=_pairs(args.columns, "--columns", number=False),
            scale=_pairs(args.scale, "--scale", number=True), overwrite=args.overwrite)
        progress(1, 1)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        for s in data["sections"]:
            low, high = s["std_N_interval"]
            flags = ", ".join(f"{name} {s[key]}" for name, key in (
                ("sigma<0.3Fm", "check_sigma_over_mean_lt_0_3"),
                ("Fm-3sigma>0", "check_stat_min_gt_0")))
            print(f"KP {s['kp_from_m']:.0f}-{s['kp_to_m']:.0f} m at {s['speed_kmh']:.0f} km/h: "
                  f"Fm {s['mean_N']:.1f} N, sigma {s['std_N']:.1f} N [{low:.1f}, {high:.1f}], "
                  f"Fm-3sigma {s['stat_min_N']:.1f} N; {flags}"
                  + (" (outside the training speeds)" if s["extrapolated"] else ""))
        print(f"written: {args.output}")
    return 0


def _monitor_wire_height_parser(kinds: Any) -> None:
    wire = kinds.add_parser(
        "wire-height", help="contact-wire height along the KP from the lower-arm angle, static "
        "and uplifted parts (SIA §2.3.1.5; model-based)")
    wire.add_argument("run", help="run file with a lower_arm_angle column [rad]")
    wire.add_argument("--pantograph", required=True, metavar="NAME",
                      help="catalog pantograph with a linkage (wbl88) or a pantograph TOML file")
    wire.add_argument("--roof-height", required=True, type=float, metavar="M",
                      help="height of the pantograph's base above the rail [m]")
    wire.add_argument("--case", default=None, metavar="CASE",
                      help="case file or catalog case whose catenary gives the uplift (without "
                      "it the static and dynamic parts are not separated)")
    wire.add_argument("--segment-m", type=float, default=1.0, help="KP bin [m] (1)")
    wire.add_argument("--mean-force", type=float, default=None, metavar="N",
                      help="mean contact force [N] (default: the linkage's static force at the "
                      "measured angle + the aerodynamic uplift at the measured speed)")
    wire.add_argument("--columns", default=None, metavar="NAME=COLUMN,...",
                      help="pantocat name = file column (time, position, speed, lower_arm_angle, "
                      "stagger)")
    wire.add_argument("--scale", default=None, metavar="NAME=FACTOR,...",
                      help="factor to SI per column (lower_arm_angle=0.0174533 for degrees)")
    wire.add_argument("-o", "--output", required=True, type=Path, help="output directory")
    wire.add_argument("--overwrite", action="store_true", help="replace an existing directory")
    _common(wire)
    wire.set_defaults(handler=_cmd_monitor_wire_height)


def _cmd_monitor_wire_height(args: argparse.Namespace) -> int:
    from pantocat.twin.height import monitor_wire_height

    with _progress(args.quiet, "monitor wire-height", unit="stage") as progress:
        progress(0, 1)
        data = monitor_wire_height(
            args.run, args.output, pantograph=args.pantograph, roof_height_m=args.roof_height,
            case=args.case, segment_m=args.segment_m, mean_force_N=args.mean_force,
            columns=_pairs(args.columns, "--columns", number=False),
            scale=_pairs(args.scale, "--scale", number=True), overwrite=args.overwrite)
        progress(1, 1)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(f"contact-wire height {data['min_m']:.3f}-{data['max_m']:.3f} m over "
              f"{data['bins']} bins of {data['segment_m']:g} m")
        if data["separated"]:
            print(f"static {data['static_min_m']:.3f}-{data['static_max_m']:.3f} m, uplift up "
                  f"to {data['uplift_max_m'] * 1000:.1f} mm under {data['mean_force_N']:.1f} N")
        else:
            print("static and dynamic parts not separated (no --case)")
        print(f"table: {data['height_m']}")
        print(f"written: {args.output}")
    return 0


def _cmd_monitor(args: argparse.Namespace) -> int:
    from pantocat.monitoring import commands

    columns = _pairs(args.columns, "--columns", number=False)
    scale = _pairs(args.scale, "--scale", number=True)
    common = {"columns": columns, "scale": scale, "overwrite": args.overwrite}
    kind = args.kpi
    with _progress(args.quiet, f"monitor {kind}", unit="stage") as progress:
        progress(0, 1)
        if kind == "wheel-flats":
            data = commands.monitor_wheel_flats(args.run, args.output, window_s=args.window_s,
                                                nominal_diameter_m=args.diameter,
                                                vmax_kmh=args.vmax, **common)
            found = (f"flat detected: circumference {data['circumference_m']:.4f} m, diameter "
                     f"{data['diameter_m']:.4f} m" if data["flat_detected"] else "no flat detected")
            lines = [f"{found}; severity {data['severity']} over {len(data['windows'])} windows",
                     f"orders over the limit: {data['orders_over_limit'] or 'none'}"]
        elif kind == "corrugation":
            bands = (commands.DEFAULT_BANDS_M if args.bands is None
                     else commands.parse_bands(args.bands))
            data = commands.monitor_corrugation(
                args.run, args.output, bands_m=bands, segment_m=args.segment_m,
                wheel_circumference=commands.parse_wheel_circumference(args.wheel_circumference),
                wheel_revolutions=args.wheel_revolutions, **common)
            lines = [f"corrugated section KP {s['kp_from_m']:.1f}-{s['kp_to_m']:.1f} m, band "
                     f"{s['band_m'][0] * 1e3:g}-{s['band_m'][1] * 1e3:g} mm, rms {s['rms']:.3g} "
                     f"{s['unit']}" for s in data["sections"]] or ["no corrugated section"]
            lines.append(f"wheel content: {data['wheel_content_reason']}"
                         + (f" (C = {data['wheel_circumference_m']:.4f} m)"
                            if data["wheel_content_removed"] else ""))
            lines.append(f"table: {data['table']}")
        elif kind == "shocks":
            thresholds = (commands.DEFAULT_THRESHOLDS_MPS2 if args.thresholds is None
                          else commands.parse_thresholds(args.thresholds))
            data = commands.monitor_shocks(args.runs, args.output, thresholds=thresholds,
                                           tolerance_m=args.tolerance, **common)
            lines = [f"KP {loc['kp_m']:.1f} m: in {loc['recurrence']} of {len(data['runs'])} "
                     f"passages, trend {loc['trend_mps2_per_passage']} m/s² per passage"
                     for loc in data["locations"]] or ["no shock"]
        else:
            data = commands.monitor_strip_modes(args.run, args.output,
                                                resolution_hz=args.resolution, **common)
            lines = [f"{s['channel']}: " + ", ".join(f"{f:.2f}" for f in s["frequencies_hz"])
                     + " Hz" for s in data["strips"]]
        progress(1, 1)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        for line in lines:
            print(line)
        print(f"written: {args.output}")
    return 0


def _monitor_strip_wear_parser(kinds: Any, common: Callable[[argparse.ArgumentParser], None]
                               ) -> None:
    wear = kinds.add_parser(
        "strip-wear", help="collector strip wear (worn graphite) from the shift of the strips' "
        "natural frequencies (SIA §3.3.2, Fig 24; model-based)",
        description="Natural frequencies of each strip from the pan-head accelerations "
        "(strip-modes), matched to the pantograph's strip model (its [head.strip] beam: the "
        "installed modes in contact against the worn fraction) and inverted into the worn "
        "fraction (0 new, 1 at the wear limit) with a 95 %% interval. Writes "
        "OUTDIR/strip_wear.json and strip_wear.png (docs/monitoring.md).")
    wear.add_argument("run", help="run file (.csv / .parquet / .h5)")
    wear.add_argument("--pantograph", required=True, metavar="NAME",
                      help="catalog pantograph with a strip declaration (wbl88), or a pantograph "
                      "or case TOML file")
    wear.add_argument("--resolution", type=float, default=0.25, metavar="HZ",
                      help="frequency resolution [Hz] (0.25)")
    wear.add_argument("--stagger", type=float, default=0.2, metavar="M",
                      help="the line's stagger amplitude [m] the contact sweeps (0.2)")
    wear.add_argument("--modes", type=int, default=2, metavar="N",
                      help="strip modes of the model matched (2)")
    common(wear)
    wear.set_defaults(handler=_cmd_monitor_strip_wear)


def _cmd_monitor_strip_wear(args: argparse.Namespace) -> int:
    from pantocat.twin.strip_wear import monitor_strip_wear

    columns = _pairs(args.columns, "--columns", number=False)
    scale = _pairs(args.scale, "--scale", number=True)
    with _progress(args.quiet, "monitor strip-wear", unit="stage") as progress:
        progress(0, 1)
        data = monitor_strip_wear(args.run, args.output, pantograph=args.pantograph,
                                  resolution_hz=args.resolution, columns=columns, scale=scale,
                                  stagger_m=args.stagger, n_modes=args.modes,
                                  overwrite=args.overwrite)
        progress(1, 1)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
        return 0
    for strip in data["strips"]:
        if strip["worn_fraction"] is None:
            print(f"{strip['channel']}: no strip mode matched ({strip['flag']})")
            continue
        lo, hi = strip["worn_fraction_interval"]
        print(f"{strip['channel']}: worn {100 * strip['worn_fraction']:.0f} % "
              f"[{100 * lo:.0f}-{100 * hi:.0f} %], graphite {strip['graphite_thickness_mm']:.1f} "
              f"mm, modes {strip['matched_modes']} ({strip['flag']})")
    print(f"written: {args.output}")
    return 0



def _cmd_report(args: argparse.Namespace) -> int:
    from pantocat.report.html import write_figures, write_report

    with _progress(args.quiet, "report", unit="part") as progress:
        progress(0, 2 if args.figures else 1)
        path = write_report(args.directory, args.output, standalone=args.standalone)
        progress(1, 2 if args.figures else 1)
        figures = write_figures(args.directory) if args.figures else []
        progress(2 if args.figures else 1, 2 if args.figures else 1)
    if args.json:
        print(json.dumps({"report": str(path), "figures": [str(f) for f in figures]}, indent=2))
    else:
        print(f"report: {path}")
        for figure in figures:
            print(f"figure: {figure}")
    return 0


def _analyze_parser(sub: Any) -> None:
    analyze = sub.add_parser(
        "analyze", help="compare runs, campaigns and measurements (filters, spectra, FBA, "
        "coherence, along the line)",
        description="Analyses of Vo Van 2014, Nåvik et al. and Carnicero 2012. A SOURCE is a run directory "
        "(result.nc), a campaign directory (signals.zarr; DIR:POINT for a design point) or a "
        "measured .csv / .parquet file (--columns maps its columns). Each writes "
        "OUTDIR/<analysis>.json and a figure (PNG, or SVG with --svg).")
    kinds = analyze.add_subparsers(dest="analysis", required=True, metavar="ANALYSIS")

    def common(p: argparse.ArgumentParser, measured: bool = True) -> None:
        p.add_argument("-o", "--output", required=True, type=Path, help="output directory")
        p.add_argument("--svg", action="store_true", help="figures as SVG instead of PNG")
        if measured:
            p.add_argument("--columns", default=None, metavar="NAME=COLUMN,...",
                           help="measured files: pantocat name = file column "
                           "(position, time, contact_force, height, stagger, speed)")
            p.add_argument("--scale", default=None, metavar="NAME=FACTOR,...",
                           help="measured files: factor to SI per column (position=1000 for km)")
            p.add_argument("--speed", type=float, default=None,
                           help="measured files without a speed column: speed [km/h]")
            p.add_argument("--position-offset", type=float, default=0.0, metavar="M",
                           help="measured files: add M metres to their positions to put them "
                           "on the model's line (0)")
            p.add_argument("--section", type=float, nargs=2, default=None,
                           metavar=("FROM", "TO"), help="positions compared [m] (default: the "
                           "simulations' statistics section)")
            filt = p.add_mutually_exclusive_group()
            filt.add_argument("--cutoff", type=float, default=20.0, metavar="HZ",
                              help="low-pass every signal at HZ first, like the standard "
                              "statistics (20)")
            filt.add_argument("--raw", action="store_true", help="compare unfiltered signals")
        _common(p)

    sweep = kinds.add_parser("cutoff-sweep", help="statistics against the low-pass cut-off "
                             "(Nåvik et al. Fig 11-12)")
    sweep.add_argument("source", help="source (a set's first member is used)")
    sweep.add_argument("--cutoffs", default="10:100:5", metavar="FROM:TO:STEP",
                       help="cut-offs [Hz] (10:100:5)")
    sweep.add_argument("--reference", type=float, default=20.0,
                       help="cut-off the changes are relative to [Hz] (20)")
    common(sweep)
    sweep.set_defaults(handler=_cmd_analyze)

    spectrum = kinds.add_parser("spectrum", help="PSD along the line and the spectrum of "
                                "differences (Vo Van 2014 Fig 7)")
    spectrum.add_argument("sources", nargs="+", help="sources")
    spectrum.add_argument("--nominal", default=None, help="source of the nominal run")
    spectrum.add_argument("--segment", type=float, default=None,
                          help="Welch segment [m] (default: four spans)")
    common(spectrum)
    spectrum.set_defaults(handler=_cmd_analyze)

    for name, text in (("fba", "frequency band analysis (Vo Van 2014 Fig 8, left)"),
                       ("coherence", "coherence between simulations and measurements "
                        "(Vo Van 2014 eq 4.1-4.3, Fig 8 right, Table 2)")):
        p = kinds.add_parser(name, help=text)
        p.add_argument("--simulations", nargs="+", required=True, help="simulation sources")
        p.add_argument("--measurements", nargs="+", required=True, help="measured sources")
        if name == "fba":
            p.add_argument("--harmonics", type=int, default=6,
                           help="span harmonics with a band each (6)")
        common(p)
        p.set_defaults(handler=_cmd_analyze)

    along = kinds.add_parser("along-line", help="local sigma/Fm (Vo Van 2014 Fig 14) and "
                             "autocorrelation against the lag (Carnicero 2012 Fig 12)")
    along.add_argument("source", help="source (a set's first member is used)")
    along.add_argument("--window", type=float, default=200.0,
                       help="half window of the local sigma/Fm [m] (200)")
    along.add_argument("--max-lag", type=float, default=200.0, help="largest lag [m] (200)")
    common(along)
    along.set_defaults(handler=_cmd_analyze)


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


@contextmanager
def _progress(quiet: bool, description: str, unit: str = "step") -> Any:
    """A tqdm bar on a terminal; elsewhere (logs, CI) a line every few seconds with done /
    total / ETA (:class:`pantocat.io.progress.LineProgress`); nothing when ``quiet``."""
    if not quiet and not sys.stderr.isatty():
        from pantocat.io.progress import LineProgress

        yield LineProgress(description, unit, sys.stderr)
        return
    from tqdm import tqdm

    bar = tqdm(total=None, desc=description, unit=unit, disable=True if quiet else None,
               file=sys.stderr, dynamic_ncols=True, leave=False)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.reset(total=total)
        bar.n = done
        bar.refresh()

    try:
        yield update
    finally:
        bar.close()


# ---- commands -----------------------------------------------------------------------------


def _cmd_run(args: argparse.Namespace) -> int:
    from pantocat.workflows import run_case

    with _progress(args.quiet, f"simulating {args.case}") as progress:
        summary = run_case(args.case, args.output, speed_kmh=args.speed,
                           pantograph=args.pantograph, overwrite=args.overwrite,
                           progress=progress, limits=_limits(args))
    _print_warnings(summary.get("warnings", []))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_statistics(summary)
        _print_domain(summary)
        print(f"results written to {args.output}")
    return 0


def _print_domain(summary: dict[str, Any]) -> None:
    """The one line saying what the run simulated of its line (issue 18 item 1)."""
    from pantocat.io.results import domain_line

    if summary.get("domain") is not None:
        print(f"  {domain_line(summary['domain'])}")


_ROWS = [
    ("mean_N", "mean contact force Fm", "N"),
    ("std_N", "standard deviation", "N"),
    ("stat_max_N", "statistical maximum Fm + 3 sigma", "N"),
    ("stat_min_N", "statistical minimum Fm - 3 sigma", "N"),
    ("max_N", "actual maximum", "N"),
    ("min_N", "actual minimum", "N"),
    ("max_uplift_support_mm", "maximum uplift at support", "mm"),
    ("contact_loss_pct", "contact loss", "%"),
]


def _print_statistics(summary: dict[str, Any]) -> None:
    print(f"contact force statistics over {summary['section_from_m']:g}-"
          f"{summary['section_to_m']:g} m at {summary['speed_kmh']:g} km/h "
          f"(Butterworth {summary['filter']['order']}, {summary['filter']['cutoff_hz']:g} Hz)")
    for key, label, unit in _ROWS:
        value = summary[key]
        text = f"{value:9.2f}" if value is not None else f"{'n/a':>9}"
        print(f"  {label:<36} {text} {unit}")
    from pantocat.signals.criteria import from_json, verdict_lines

    print("acceptance criteria (pantocat.signals.criteria):")
    for line in verdict_lines(from_json(summary["criteria"])):
        print(line)
    rt = summary.get("realtime_factor")
    print(f"  simulated {summary['simulated_s']:.2f} s in {summary['wall_s']:.2f} s"
          + (f" (realtime factor {rt:.2f})" if rt else ""))


def _cmd_validate(args: argparse.Namespace) -> int:
    from pantocat.verification import en50318

    speeds = tuple(sorted(set(args.speed))) if args.speed else en50318.SPEEDS_KMH
    results = []
    for speed in speeds:
        with _progress(args.quiet, f"EN 50318 reference model at {speed} km/h") as progress:
            results.extend(en50318.validate((speed,), progress=progress))
    passed = all(r.passed for r in results)
    if args.json:
        print(json.dumps({str(r.speed_kmh): r.to_dict() for r in results}, indent=2))
    else:
        units = {key: unit for key, _, unit in _ROWS}
        labels = {key: label for key, label, _ in _ROWS}
        for r in results:
            print(f"EN 50318:2002 reference model (reconstruction) at {r.speed_kmh} km/h:")
            for c in r.checks:
                mark = "pass" if c.passed else "FAIL"
                print(f"  {labels[c.key]:<36} {c.value:9.2f} {units[c.key]:<3} "
                      f"range {c.lower:g} .. {c.upper:g}  {mark}")
        print("all quantities inside their ranges" if passed
              else "some quantities are outside their ranges")
        print("note: the model is a reconstruction; see `pantocat catalog show en50318-2002`")
    return 0 if passed else 1


def _cmd_catalog_list(args: argparse.Namespace) -> int:
    from pantocat import catalog

    entries = catalog.entries()
    if args.json:
        print(json.dumps([{"name": e.name, "kind": e.kind, "title": e.title, "status": e.status}
                          for e in entries.values()], indent=2))
        return 0
    width = max(len(n) for n in entries)
    for entry in entries.values():
        print(f"{entry.name:<{width}}  {entry.kind:<10}  {entry.title}")
    return 0


def _cmd_catalog_show(args: argparse.Namespace) -> int:
    from pantocat import catalog

    entry = catalog.get(args.name, field_name="NAME")
    print(f"{entry.name} ({entry.kind}): {entry.title}")
    print(f"status: {entry.status}")
    _print_list("sources", entry.sources)
    _print_list("assumed (not from a source)", entry.assumptions)
    _print_list("caveats", entry.caveats)
    print("\ndata file:")
    body = entry.text.split("\n[meta]")[0].rstrip()
    print(body)
    return 0


def _print_list(title: str, items: Sequence[str]) -> None:
    if items:
        print(f"{title}:")
        for item in items:
            print(f"  - {item}")


def _cmd_elasticity(args: argparse.Namespace) -> int:
    from pantocat.workflows import elasticity_study

    summary = elasticity_study(args.case, args.start, args.end, args.step, args.force,
                               args.output, args.overwrite)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        force = summary["force_N"]
        print(f"static elasticity under {force:g} N from {summary['from_m']:g} to "
              f"{summary['to_m']:g} m:")
        print(f"  mean {summary['elasticity_mean_mm_per_N']:.4f} mm/N, "
              f"max {summary['elasticity_max_mm_per_N']:.4f}, "
              f"min {summary['elasticity_min_mm_per_N']:.4f}, "
              f"uniformity {summary['uniformity']:.3f}")
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from pantocat.campaign import campaign_report, load_campaign, run_campaign

    campaign, base = load_campaign(args.campaign)
    try:
        with _progress(args.quiet, "campaign", unit="sample") as progress:
            run_campaign(campaign, base, args.output, workers=args.workers,
                         resume=args.resume, scheduler=args.scheduler,
                         local_cluster=args.local_cluster, progress=progress,
                         notice=lambda message: print(f"note: {message}", file=sys.stderr),
                         limits=_limits(args), stepper=_ensemble_backend(args.backend))
    except (KeyboardInterrupt, SystemExit, OutputError) as exc:
        if isinstance(exc, OutputError):
            print(f"error: {exc}", file=sys.stderr)
        _campaign_kept(args, "stopped" if isinstance(exc, OutputError) else "interrupted")
        if isinstance(exc, SystemExit):
            return exc.code if isinstance(exc.code, int) else 1
        return 2 if isinstance(exc, OutputError) else 130
    report = campaign_report(args.output)
    _print_campaign(report, args.json)
    return 1 if any(entry["failed"] for entry in report.values()) else 0


def _backend_option(parser: argparse.ArgumentParser) -> None:
    """``--backend {cpu,gpu}`` of ``pantocat campaign``."""
    parser.add_argument(
        "--backend", choices=("cpu", "gpu"), default="cpu",
        help="cpu (default): each sample on its own; gpu: a design point's samples prepared "
             "here and stepped together on a CUDA GPU (pip install \"pantocat[gpu]\"; "
             "installation and height_spectrum campaigns, one pantograph without a pan head)")


def _ensemble_backend(name: str) -> Any:
    """The campaign's ensemble backend: None for ``cpu``; the GPU's for ``gpu``."""
    if name != "gpu":
        return None
    # The one lazy import of the GPU backend (numba.cuda and its toolkit): only when --backend
    # gpu is chosen, so the CPU path never loads it.
    try:
        from pantocat.dynamics.gpu import GpuEnsemble
    except ImportError as exc:
        raise CaseError("backend", "gpu", f"numba.cuda, which cannot be imported ({exc}): pip "
                        "install \"pantocat[gpu]\"") from None
    return GpuEnsemble()


def _campaign_kept(args: argparse.Namespace, what: str) -> None:
    """Say how many runs of a stopped campaign are stored and how to continue it."""
    from pantocat.campaign.store import PARTS_DIR, STATUS_FILE

    output = Path(args.output)
    try:
        counts = json.loads((output / STATUS_FILE).read_text(encoding="utf-8"))["counts"]
        total = int(counts["total"])
    except (OSError, ValueError, KeyError, TypeError):
        print(f"{what}: nothing was written", file=sys.stderr)
        return
    done = sum(1 for _ in (output / PARTS_DIR).glob("*.parquet"))
    print(f"{what}: {done} of {total} runs are stored in {output}; continue with: pantocat "
          f"campaign {args.campaign} -o {output} --resume", file=sys.stderr)


def _cmd_campaign_report(args: argparse.Namespace) -> int:
    from pantocat.campaign import CampaignStore, campaign_report
    from pantocat.campaign.figures import campaign_figures

    with _progress(args.quiet, "campaign report", unit="stage") as progress:
        progress(0, 2)
        store = CampaignStore(args.directory)  # read once for the numbers and the figures
        report = campaign_report(store)
        progress(1, 2)
        figures = campaign_figures(store)  # matplotlib: after the numbers
        progress(2, 2)
    _print_campaign(report, args.json)
    if not args.json:
        for path in figures:
            print(f"figure: {path}")
    return 0


def _pairs(text: str | None, option: str, number: bool) -> dict[str, Any]:
    """``a=b,c=d`` of an option, as a dict (values as floats with ``number``)."""
    out: dict[str, Any] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise CaseError(option, item, "NAME=VALUE pairs separated by commas")
        try:
            out[key.strip()] = float(value) if number else value.strip()
        except ValueError:
            raise CaseError(option, item, "a number after '='") from None
    return out


def _cmd_analyze(args: argparse.Namespace) -> int:
    from pantocat.analysis import analysis_summary, run_analysis

    kind = args.analysis
    with _progress(args.quiet, f"analyze {kind}", unit="stage") as progress:
        progress(0, 1)
        data, written = run_analysis(
            kind, args.output, svg=args.svg,
            columns=_pairs(args.columns, "--columns", number=False),
            scale=_pairs(args.scale, "--scale", number=True), speed_kmh=args.speed,
            position_offset=args.position_offset,
            cutoff_hz=None if args.raw else args.cutoff,
            section=None if args.section is None else tuple(args.section),
            **{name: getattr(args, name) for name in (
                "source", "sources", "nominal", "simulations", "measurements", "cutoffs",
                "reference", "segment", "harmonics", "window", "max_lag") if hasattr(args, name)})
        progress(1, 1)
    if args.json:
        print(json.dumps(analysis_summary(kind, data), indent=2))
    else:
        for line in _analysis_lines(kind, data):
            print(line)
        print(f"written: {', '.join(str(path) for path in written)}")
    return 0


def _analysis_lines(kind: str, data: dict[str, Any]) -> list[str]:
    if kind == "cutoff-sweep":
        lines = [f"{'cut-off Hz':>10} {'mean N':>8} {'sigma N':>8} {'min N':>8} {'max N':>8} "
                 f"{'d sigma':>8} {'d max':>8} {'d min':>8}"]
        for k, f in enumerate(data["cutoff"]):
            lines.append(f"{f:10.1f} {data['mean'][k]:8.2f} {data['std'][k]:8.2f} "
                         f"{data['min'][k]:8.2f} {data['max'][k]:8.2f} "
                         f"{100 * data['relative_std'][k]:+7.1f}% "
                         f"{100 * data['relative_max'][k]:+7.1f}% "
                         f"{100 * data['relative_min'][k]:+7.1f}%")
        return lines
    if kind == "coherence":
        lo, hi = data["band_Hz"]
        return [f"mean coherence {lo:g}-{hi:g} Hz, {name}: {100 * v:.1f} %"
                for name, v in data["mean_coherence"].items()]
    from pantocat.analysis import analysis_summary

    summary = analysis_summary(kind, data)
    return [f"{k}: {v}" for k, v in summary.items()]


def _print_campaign(report: dict[str, dict[str, Any]], as_json: bool) -> None:
    if as_json:
        print(json.dumps(report, indent=2, allow_nan=False))
        return
    keys = ("M3", "Mnom", "Min3", "Max3", "S3", "S1", "S2")
    print(f"{'design point':<16} {'km/h':>6} {'n':>5} {'failed':>6} "
          + " ".join(f"{k:>8}" for k in keys) + f" {'Fm':>7} {'Fm-3s min':>9} {'limits':>7}")
    for name, entry in report.items():
        cells = []
        for key in keys:
            value = entry.get(key)
            cells.append(f"{value:8.4f}" if isinstance(value, float) else f"{'n/a':>8}")
        if "Fm_N" in entry:
            verdict = "ok" if entry["within_limits"] else "outside"
            cells.append(f"{entry['Fm_N']['mean']:7.1f} {entry['Fm_minus_3sigma_N']['min']:9.1f} "
                         f"{verdict:>7}")
        print(f"{name:<16} {entry['speed_kmh']:6.1f} {entry['samples']:>5} "
              f"{entry['failed']:>6} " + " ".join(cells))
    print("Fm: mean over the samples [N]; Fm-3s min: the lowest Fm - 3 sigma [N]; limits: every "
          "sample's Fm within the mean-force limit curves and Fm - 3 sigma > 0")
    _print_campaign_verdicts(report)
    tracks = {name: entry["track"] for name, entry in report.items() if "track" in entry}
    if tracks:
        from pantocat.campaign.irregularities import TRACK_QUANTITIES

        heads = ("disp range mm", "disp sigma mm", "max N", "min N", "sigma N")
        print("\ntrack irregularity: median over the samples (change from the line without "
              "irregularity)")
        print(f"{'design point':<16} {'class':>5} " + " ".join(f"{h:>17}" for h in heads)
              + f" {'coh F':>6} {'coh z':>6} {'wheel':>6}")
        for name, track in tracks.items():
            cells = []
            for key in TRACK_QUANTITIES:
                box = track[key]
                change = box.get("median_change")
                cells.append(f"{box['median']:8.2f} ({100 * change:+5.1f}%)" if change is not None
                             else f"{box['median']:17.2f}")
            coherence = track.get("coherence", {})
            coh = [coherence.get(f"{k}_mean_0_20_Hz") for k in ("contact_force", "contact_height")]
            cells += [f"{v:6.2f}" if v is not None else f"{'n/a':>6}" for v in coh]
            cells.append(f"{track['wheel_load_ratio_max']:6.2f}"
                         + ("" if track["linear_contact_holds"] else " (contact lost: the "
                            "linear wheel model does not hold)"))
            cls = track["track_class"] if track["track_class"] is not None else "-"
            print(f"{name:<16} {cls!s:>5} " + " ".join(cells))
        print("coh F, coh z: mean coherence 0-20 Hz of the track profile with the contact force "
              "and the contact-point displacement (unrelated signals: 1 / segments); wheel: "
              "largest dynamic / static wheel load")


def _print_campaign_verdicts(report: dict[str, dict[str, Any]]) -> None:
    from pantocat.signals.criteria import from_json, verdict_lines

    for name, entry in report.items():
        if "criteria" in entry:
            print(f"\nacceptance criteria of {name}, over every sample and the nominal run:")
            for line in verdict_lines(from_json(entry["criteria"])):
                print(line)


def _cmd_pantograph_response(args: argparse.Namespace) -> int:
    from pantocat.workflows import pantograph_response

    summary = pantograph_response(args.pantograph, args.fmin, args.fmax, args.points,
                                  args.output, args.overwrite)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{summary['pantograph']}: natural frequencies on its base "
              + ", ".join(f"{f:.2f}" for f in summary["natural_frequencies_hz"]) + " Hz")
        for peak in summary["head_receptance_peaks"]:
            print(f"  head receptance peak {peak['receptance_mm_per_N']:.3f} mm/N at "
                  f"{peak['frequency_hz']:.2f} Hz")
    return 0


def _cmd_batch(args: argparse.Namespace) -> int:
    from pantocat.campaign.batch import BATCH_FILE, run_batch
    from pantocat.campaign.samples import load_samples, speed_samples
    from pantocat.io.case_file import load_case

    case = load_case(args.case)
    try:
        if args.samples is not None:
            samples = load_samples(args.samples, case)
        else:
            samples = speed_samples(args.speeds, case)
    except CaseErrors as exc:
        print("error: the samples are not valid:", file=sys.stderr)
        for err in exc.errors:
            print(f"  {_as_flags(err)}", file=sys.stderr)
        return 2
    _check_batch_cost(args, case, samples)
    output = Path(args.output)
    try:
        with _progress(args.quiet, f"batch of {len(samples)} samples", unit="sample") as progress:
            summary = run_batch(case, samples, output, workers=args.workers,
                                signals=not args.no_signals, overwrite=args.overwrite,
                                progress=progress)
    except (KeyboardInterrupt, SystemExit) as exc:  # Ctrl-C, or SIGTERM made SystemExit
        record = output / BATCH_FILE
        if record.is_file() and '"status": "interrupted"' in record.read_text(encoding="utf-8"):
            print(f"interrupted: the samples finished so far are in {output}", file=sys.stderr)
        else:
            print("interrupted: nothing was written", file=sys.stderr)
        if isinstance(exc, SystemExit):
            return exc.code if isinstance(exc.code, int) else 1
        return 130
    if args.json:
        print(json.dumps(summary.to_dict(), indent=2))
    else:
        _print_batch(summary)
    return 0 if summary.ok else 1


def _print_batch(summary: Any) -> None:
    width = max(8, *(len(s.name) for s in summary.samples))
    print(f"{'sample':<{width}} {'Fm [N]':>8} {'sigma':>8} {'max':>8} {'min':>8}  status")
    for s in summary.samples:
        stats = s.statistics or {}
        cells = "".join(f" {stats[k]:8.2f}" if stats.get(k) is not None else f" {'':8}"
                        for k in ("mean_N", "std_N", "max_N", "min_N"))
        status = s.status if s.error is None else f"{s.status}: {s.error}"
        print(f"{s.name:<{width}}{cells}  {status}")
    rate = summary.samples_per_minute
    print(f"{summary.n_samples} samples: {summary.n_ok} ok, {summary.n_failed} failed, in "
          f"{summary.wall_s:.1f} s on {summary.workers} worker(s)"
          + (f" ({rate:.1f} samples/min)" if rate != float("inf") else ""))
    print(f"results written to {summary.output}")




def _twin_train_wear_parser(kinds: Any) -> None:
    wear = kinds.add_parser(
        "train-wear", help="contact-wire wear from collector accelerations, speed and current "
        "(SIA §2.3.1.4, Fig 20-22)",
        description="Simulate CASE over speeds x installation levels x runs; for each run, KP "
        "section and demanded current compute the wires' normalized wear rate (SIA eq 24-31: "
        "contact resistance, current shared over the contact points, NWR) and fit the mean NWR "
        "of each wire and its max/mean ratio to the strip accelerations, speed and current. "
        "Writes the model file (JSON: coefficients, training set, cross-validated accuracy).")
    _training_options(wear)
    wear.add_argument("--currents", default="250,500,1000", metavar="A,...",
                      help="demanded currents [A] evaluated on every run (250,500,1000)")
    wear.add_argument("--bin-m", type=float, default=1.0, metavar="M",
                      help="bin of the wear profile whose largest value makes the ratio [m] (1)")
    wear.set_defaults(handler=_cmd_twin_train_wear)


def _cmd_twin_train_wear(args: argparse.Namespace) -> int:
    from pantocat.io.case_file import load_case
    from pantocat.twin.wear_commands import train_wear

    case = load_case(args.case)
    speeds = _float_list(args.speeds, "--speeds")
    levels = _int_list(args.levels, "--levels")
    currents = _float_list(args.currents, "--currents")
    with _progress(args.quiet, "training runs", unit="run") as progress:
        data = train_wear(case, args.output, speeds_kmh=speeds, levels=levels, runs=args.runs,
                          seed=args.seed, currents_a=currents, section_m=args.section_m,
                          bin_m=args.bin_m, work=args.work, workers=args.workers,
                          scheduler=args.scheduler, local_cluster=args.local_cluster,
                          resume=args.resume, overwrite=args.overwrite, progress=progress)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(f"trained on {data['rows']} rows ({data['runs_failed']} runs failed)")
        for name, acc in data["accuracy"].items():
            print(f"{name}: cross-validated R2 {acc['r2']:.3f}, mean relative error "
                  f"{acc['relative_error']:.1%}")
        print(f"written: {data['model']}")
    return 0


def _monitor_wire_wear_parser(kinds: Any, common: Any) -> None:
    wear = kinds.add_parser(
        "wire-wear", help="contact-wire wear per KP section from the pan-head accelerations, "
        "speed and current with a trained model (SIA §2.3.1.4.3)",
        description="Estimate each contact wire's mean normalized wear rate [mm3/km] and its "
        "max/mean ratio per KP section, with 95 %% intervals, with a model of `pantocat twin "
        "train-wear`. The current comes from the run's `current` column [A], else --current, "
        "else --traction (SIA eq 30-31 from the measured speed).")
    wear.add_argument("run", help="run file (.csv / .parquet / .h5)")
    wear.add_argument("--model", required=True, type=Path, help="wear model (.json)")
    wear.add_argument("--section-m", type=float, default=None, metavar="M",
                      help="KP section [m] (default: the model's, 100)")
    wear.add_argument("--current", type=float, default=None, metavar="A",
                      help="a constant current [A] when the run has no current column")
    wear.add_argument("--traction", default=None, metavar="NAME=VALUE,...",
                      help="traction description when the run has no current column: mass_kg, "
                      "efficiency, line_voltage_v, resistance_a_n, resistance_b_n_s_per_m, "
                      "resistance_c_n_s2_per_m2, auxiliary_power_w")
    common(wear)
    wear.set_defaults(handler=_cmd_monitor_wire_wear)


def _cmd_monitor_wire_wear(args: argparse.Namespace) -> int:
    from pantocat.twin.wear_commands import monitor_wire_wear, traction_from_pairs

    traction = (None if args.traction is None
                else traction_from_pairs(_pairs(args.traction, "--traction", number=True)))
    with _progress(args.quiet, "monitor wire-wear", unit="stage") as progress:
        progress(0, 1)
        data = monitor_wire_wear(
            args.run, args.output, model=args.model, section_m=args.section_m,
            current_a=args.current, traction=traction,
            columns=_pairs(args.columns, "--columns", number=False),
            scale=_pairs(args.scale, "--scale", number=True), overwrite=args.overwrite)
        progress(1, 1)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        for s in data["sections"]:
            wires = "; ".join(
                f"wire {w['wire'] + 1} NWR {w['nwr_mean_mm3_per_km']:.3g} mm3/km "
                f"[{w['nwr_mean_interval'][0]:.3g}, {w['nwr_mean_interval'][1]:.3g}], "
                f"max/mean {w['max_mean_ratio']:.2f}" for w in s["wires"])
            print(f"KP {s['kp_from_m']:.0f}-{s['kp_to_m']:.0f} m at {s['speed_kmh']:.0f} km/h, "
                  f"{s['current_a']:.0f} A: {wires}")
        print(f"written: {args.output}")
    return 0



def _monitor_store_parser(kinds: Any) -> None:
    """``monitor ingest|query|alarms``: the KPI store (issue 17; docs/kpi-store.md)."""
    store_help = "DuckDB file path (created when missing) or postgresql:// URL"
    ingest = kinds.add_parser(
        "ingest", help="store KPI outputs (a KPI command's output directory or its JSON, plus "
        "optionally the run file) in the KPI store; atomic and idempotent per output")
    ingest.add_argument("runs", nargs="+", metavar="RUN",
                        help="KPI output directory, <kind>.json, or the run file of one")
    ingest.add_argument("--store", required=True, help=store_help)
    for name in ("line", "track", "direction", "vehicle", "asset"):
        ingest.add_argument(f"--{name}", default=None, help=f"{name} (overrides the run's "
                            "metadata)")
    ingest.add_argument("--date", default=None, metavar="YYYY-MM-DD",
                        help="day of the passage (overrides the run's start)")
    ingest.add_argument("--kp-bin-m", type=float, default=None, metavar="M",
                        help="KP bin of a new store [m] (1)")
    _common(ingest)
    ingest.set_defaults(handler=_cmd_monitor_ingest)

    query = kinds.add_parser("query", help="KPI values from the KPI store (raw rows)")
    query.add_argument("--store", required=True, help=store_help)
    query.add_argument("--kpi", required=True, help="KPI name (e.g. contact_force_max, shock)")
    for name in ("line", "track", "direction", "item", "vehicle", "asset"):
        query.add_argument(f"--{name}", default=None, help=f"only this {name}")
    query.add_argument("--from-kp", type=float, default=None, metavar="M")
    query.add_argument("--to-kp", type=float, default=None, metavar="M")
    query.add_argument("--from-date", default=None, metavar="YYYY-MM-DD")
    query.add_argument("--to-date", default=None, metavar="YYYY-MM-DD")
    query.add_argument("--limit", type=int, default=None, help="at most this many rows")
    _common(query)
    query.set_defaults(handler=_cmd_monitor_query)

    alarm = kinds.add_parser("alarms", help="alarms of the latest day per KP bin or asset "
                             "(alert / intervention / immediate action)")
    alarm.add_argument("--store", required=True, help=store_help)
    alarm.add_argument("--thresholds", default=None, metavar="TOML",
                       help="thresholds file (default: pantocat/store/data/thresholds.toml)")
    alarm.add_argument("--line", default=None, help="only this line")
    alarm.add_argument("--track", default=None, help="only this track")
    _common(alarm)
    alarm.set_defaults(handler=_cmd_monitor_alarms)

    demo = kinds.add_parser("demo", help="fill a KPI store with a synthetic fleet: a line, a "
                            "year of daily passes, every KPI (pantocat.store.demo)")
    demo.add_argument("--store", required=True, help=store_help)
    demo.add_argument("--days", type=int, default=365, help="days of daily passes (365)")
    demo.add_argument("--length-km", type=float, default=50.0, help="line length [km] (50)")
    demo.add_argument("--bin-m", type=float, default=10.0,
                      help="KP bin [m] of the values and of a new store (10)")
    demo.add_argument("--start", default="2026-01-01", metavar="YYYY-MM-DD",
                      help="first day (2026-01-01)")
    demo.add_argument("--seed", type=int, default=17, help="random seed (17)")
    demo.add_argument("--runs-dir", default=None, metavar="DIR",
                      help="where the measured demo runs go (raw signals for the dashboard's "
                      "drill-down; default: STORE_runs/ beside a DuckDB file, ./pantocat-demo-"
                      "runs for PostgreSQL)")
    demo.add_argument("--no-runs", action="store_true",
                      help="KPI-level values only: no measured run files")
    _common(demo)
    demo.set_defaults(handler=_cmd_monitor_demo)
    _monitor_serve_parser(kinds)


def _monitor_serve_parser(kinds: Any) -> None:
    """``monitor serve``: the KPI dashboard (issue 17 item 4; docs/dashboard.md)."""
    serve = kinds.add_parser(
        "serve", help="the KPI dashboard in a browser: KPI along the line and over time, "
        "shocks, alarms, drill-down to the raw signal (read-only)")
    serve.add_argument("--store", required=True,
                       help="KPI store: a DuckDB file or a postgresql:// URL (read-only)")
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to listen on (127.0.0.1: this machine only; any other "
                       "needs a token)")
    serve.add_argument("--port", type=int, default=8050, help="port (8050; 0: any free one)")
    serve.add_argument("--token", default=None,
                       help="the token clients must give (default: none on localhost, a "
                       "random one printed at start elsewhere; also PANTOCAT_DASHBOARD_TOKEN)")
    serve.add_argument("--thresholds", default=None, metavar="TOML",
                       help="alarm thresholds file (default: pantocat/store/data/thresholds.toml)")
    serve.set_defaults(handler=_cmd_monitor_serve)


def _cmd_monitor_serve(args: argparse.Namespace) -> int:
    from pantocat.dashboard import serve

    token = args.token or os.environ.get("PANTOCAT_DASHBOARD_TOKEN") or None
    serve(args.store, host=args.host, port=args.port, token=token,
          thresholds=args.thresholds)
    return 0


def _cmd_monitor_ingest(args: argparse.Namespace) -> int:
    from pantocat.store import KpiStore

    overrides = {k: getattr(args, k) for k in ("line", "track", "direction", "vehicle",
                                                "asset", "date") if getattr(args, k)}
    with KpiStore(args.store, kp_bin_m=args.kp_bin_m) as store:
        try:
            data = store.ingest(args.runs, overrides=overrides)
        except CaseError as exc:
            if exc.field == "runs":
                raise CaseError("RUN", exc.value, exc.allowed) from None
            raise
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        for r in data["runs"]:
            state = "stored" if r["stored"] else "already stored"
            print(f"{r['kind']}: {r['values']} values {state} ({r['run_id'][:12]}, "
                  f"{r['kpi_file']})")
        print(f"{data['stored']} stored, {data['skipped']} already there, {data['values']} "
              f"values in {data['store']}")
    return 0


def _cmd_monitor_query(args: argparse.Namespace) -> int:
    from pantocat.store import KpiStore

    filters = {k: getattr(args, k) for k in ("line", "track", "direction", "item", "vehicle",
                                              "asset", "from_kp", "to_kp", "from_date",
                                              "to_date")}
    with KpiStore(args.store) as store:
        rows = store.query(args.kpi, limit=args.limit, **filters)
    if args.json:
        print(json.dumps({"kpi": args.kpi, "rows": rows}, indent=2, allow_nan=False))
    else:
        print("day         line  track  dir   kp_from_m   kp_to_m  item  value  unit")
        for r in rows:
            kp0 = "" if r["kp_from_m"] is None else f"{r['kp_from_m']:.1f}"
            kp1 = "" if r["kp_to_m"] is None else f"{r['kp_to_m']:.1f}"
            print(f"{r['day']}  {r['line']}  {r['track']}  {r['direction']}  {kp0}  {kp1}  "
                  f"{r['item']}  {r['value']:.6g}  {r['unit']}")
        print(f"{len(rows)} rows of {args.kpi}")
    return 0


def _cmd_monitor_demo(args: argparse.Namespace) -> int:
    from datetime import date as _date

    from pantocat.store import KpiStore
    from pantocat.store.demo import fill_demo

    try:
        start = _date.fromisoformat(args.start)
    except ValueError:
        raise CaseError("--start", args.start, "a date YYYY-MM-DD") from None
    try:  # a new store takes the demo's bin; an existing one keeps its own
        store = KpiStore(args.store, kp_bin_m=args.bin_m)
    except CaseError as exc:
        if exc.field != "kp_bin_m":
            raise
        store = KpiStore(args.store)
    runs_dir = None
    if not args.no_runs:
        if args.runs_dir is not None:
            runs_dir = Path(args.runs_dir)
        elif str(args.store).startswith(("postgresql://", "postgres://")):
            runs_dir = Path("pantocat-demo-runs")
        else:
            runs_dir = Path(str(args.store) + "_runs")
        runs_dir = runs_dir.resolve()
    with store, _progress(args.quiet, "monitor demo", unit="day") as progress:
        data = fill_demo(store, days=args.days, length_km=args.length_km, bin_m=args.bin_m,
                         start=start, seed=args.seed, runs_dir=runs_dir, progress=progress)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(f"demo line {data['line']}: {data['days']} days over {data['length_km']:g} km "
              f"at {data['bin_m']:g} m bins: {data['runs_stored']} days stored "
              f"({data['runs_skipped']} already there), {data['values']} values in "
              f"{data['store']}")
    return 0


def _cmd_monitor_alarms(args: argparse.Namespace) -> int:
    from pantocat.store import KpiStore, alarms, load_thresholds

    thresholds = None if args.thresholds is None else load_thresholds(args.thresholds)
    with KpiStore(args.store) as store:
        data = alarms(store, thresholds, line=args.line, track=args.track)
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        for a in data["alarms"]:
            where = (f"KP {a['kp_from_m']:.1f}-{a['kp_to_m']:.1f} m" if a["kp_m"] is not None
                     else f"{a['vehicle']} {a['asset']}")
            print(f"{a['level']:<16} {a['kpi']} {a['item']} {a['line']}/{a['track']}/"
                  f"{a['direction']} {where} {a['day']}: {a['statistic']} {a['value']:.4g} "
                  f"{a['unit']} (threshold {a['threshold']:g})")
        counts = ", ".join(f"{n} {k}" for k, n in data["counts"].items())
        print(f"{len(data['alarms'])} alarms ({counts})")
    return 0


def _limit_options(parser: argparse.ArgumentParser) -> None:
    """The cost limits of a run (issue 21; :mod:`pantocat.dynamics.cost`)."""
    group = parser.add_argument_group("cost limits (estimated before anything runs)")
    group.add_argument("--max-memory", type=float, default=None, metavar="GB",
                       help="largest estimated memory of the runs at once [GB] (default: half "
                            "of this machine's memory)")
    group.add_argument("--max-time", type=float, default=None, metavar="S",
                       help="longest estimated time of one run on an idle core [s] (default 3600)")
    group.add_argument("--no-limits", action="store_true",
                       help="run whatever the estimated memory and time")


def _limits(args: argparse.Namespace) -> Any:
    """The :class:`~pantocat.dynamics.cost.Limits` of ``--max-memory``, ``--max-time`` and
    ``--no-limits``."""
    import math

    from pantocat.dynamics.cost import Limits

    if args.no_limits:
        return Limits.none()
    default = Limits.default()
    for name, value in (("--max-memory", args.max_memory), ("--max-time", args.max_time)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise CaseError(name, value, "must be a finite number > 0")
    return Limits(default.max_memory_bytes if args.max_memory is None else args.max_memory * 1e9,
                  default.max_time_s if args.max_time is None else args.max_time)


def _check_batch_cost(args: argparse.Namespace, case: Any, samples: Sequence[Any]) -> None:
    """Refuse a batch one of whose samples exceeds the cost limits (errors name the sample)."""
    from pantocat.campaign.executors import check_executor
    from pantocat.dynamics.cost import cost_errors, estimate_cost
    from pantocat.model.case import replace

    limits = _limits(args)
    concurrent = min(check_executor(args.workers), len(samples))
    errors: list[CaseError] = []
    for k, sample in enumerate(samples):
        variant = replace(case, **dict(sample.overrides)) if sample.overrides else case
        errors += cost_errors(variant, estimate_cost(variant), limits, concurrent=concurrent,
                              prefix=f"samples[{k}] ({sample.name}): ")
    if errors:
        raise CaseErrors(errors)


def _print_warnings(warnings: Sequence[str]) -> None:
    for text in warnings:
        print(f"warning: {text}", file=sys.stderr)


def _check_parser(sub: Any) -> None:
    check = sub.add_parser(
        "check", help="validate a case or campaign file and estimate its cost; writes nothing",
        description="Everything `pantocat run` (a case) or `pantocat campaign` (a campaign "
        "file) validates before it starts, plus the estimated time steps, DOFs, memory and "
        "wall time (pantocat.dynamics.cost) against the limits. Exit 0 when it would run, 2 "
        "when not; nothing is written.")
    check.add_argument("file", help="case file, campaign file (TOML, told apart by its "
                       "design_points, irregularity, samples or seed) or catalog case")
    check.add_argument("--workers", type=int, default=None,
                       help="a campaign's worker processes (default: all cores)")
    _common(check)
    _limit_options(check)
    check.set_defaults(handler=_cmd_check)


def _cmd_check(args: argparse.Namespace) -> int:
    import tomllib

    from pantocat.dynamics.cost import cost_errors, estimate_cost
    from pantocat.io.case_file import load_case

    limits = _limits(args)
    path = Path(args.file)
    kind = "case"
    if path.is_file() and path.suffix == ".toml":
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            data = {}  # the case loader says what is wrong with it
        if any(k in data for k in ("design_points", "irregularity", "samples", "seed")):
            kind = "campaign"  # a campaign's own tables (a case has none of them)
    data_out: dict[str, Any] = {"file": args.file, "kind": kind,
                                "limits": {"max_memory_bytes": limits.max_memory_bytes,
                                           "max_time_s": limits.max_time_s}}
    if kind == "campaign":
        from pantocat.campaign.executors import check_executor
        from pantocat.campaign.spec import campaign_cost, load_campaign

        campaign, base = load_campaign(path)
        workers = check_executor(args.workers)
        runs = (campaign.samples + 1) * len(campaign.design_points)
        data_out.update(campaign_cost(campaign, base, limits, concurrent=min(workers, runs)))
    else:
        case = load_case(args.file)
        cost = estimate_cost(case)
        errors = cost_errors(case, cost, limits)
        if errors:
            raise CaseErrors(errors)
        data_out.update(cost.to_dict())
    if args.json:
        print(json.dumps(data_out, indent=2, allow_nan=False))
        return 0
    print(f"{args.file}: a valid {kind}")
    points = data_out.get("design_points", [data_out])
    for point in points:
        name = f"{point['name']}: " if "name" in point else ""
        print(f"  {name}{point['steps']} steps, {point['dofs']} DOFs, {point['droppers']} "
              f"droppers ({point['domain']} model of {point['line_length_m'] / 1000:.3g} km "
              "of line); estimated "
              f"{point['memory_bytes'] / 1e9:.3g} GB and {point['time_s']:.3g} s per run")
    if kind == "campaign":
        print(f"  {data_out['runs']} runs on {data_out['concurrent']} worker(s): estimated "
              f"{data_out['memory_bytes'] / 1e9:.3g} GB and {data_out['time_s']:.3g} s in all")
    mem, tim = limits.max_memory_bytes, limits.max_time_s
    print("  limits: " + ("none" if mem is None and tim is None else
                          f"{'-' if mem is None else f'{mem / 1e9:.3g} GB'} memory, "
                          f"{'-' if tim is None else f'{tim:.3g} s'} per run"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
