"""``pantocat report DIR``: one HTML page of a result or campaign directory.

Built only from what the directory stores, and readable offline: plotly's JavaScript is written
once beside the page (``plotly-<version>.min.js``; ``standalone`` embeds it instead, no CDN
either way). A run's page holds the run settings (pantocat version, date, dt, element length,
integrator, filter), the statistics table with the EN 50318 ranges (for the reference case at
250 or 300 km/h), the acceptance criteria (:mod:`pantocat.signals.criteria`, as in
``statistics.json``), interactive plots of the contact force (raw and filtered) against
position, the uplift at the supports, the pantograph's DOFs, the contact-force spectrum and the
static contact-wire height and stagger (lines decimated to keep the page small), the dropper
schedule, the normalized case and the caveats of the catalog entries it was built from. A
campaign's page holds the campaign criteria per design point (S1 ... Mnom, the mean force,
Fm - 3 sigma and the mean-force limits), the acceptance criteria over every sample, the
speed-sweep certification figure, the sigma / Fm histograms and the design-point scatter. Every
number in a table carries its full value in ``data-value`` (the browser test compares them with
the directory's files). :mod:`pantocat.report.figures` draws the same figures as PNG/SVG."""

from __future__ import annotations

import base64
import html
import json
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from pantocat import catalog
from pantocat.campaign.irregularities import TRACK_QUANTITIES
from pantocat.campaign.statistics import campaign_report
from pantocat.campaign.store import CampaignStore
from pantocat.errors import CaseError, ResultFileError, require
from pantocat.io.atomic import write_text_atomic
from pantocat.io.case_file import case_from_dict, dump_case
from pantocat.io.results import (
    DROPPER_SCHEDULE_FILE,
    STATISTICS_FILE,
    domain_line,
    dropper_schedule,
    read_dataset,
)
from pantocat.model.case import Case, replace
from pantocat.plotting.figures import plot_speed_sweep
from pantocat.report.figures import (
    MAX_POINTS,
    campaign_figures_data,
    run_figures,
    to_matplotlib,
    to_plotly,
)
from pantocat.signals.criteria import Verdict, from_json, overall, run_verdicts
from pantocat.standards import en50318
from pantocat.variability.criteria import CRITERIA
from pantocat.verification.en50318 import reference_case

REPORT_FILE = "report.html"

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
td.pass { color: #176f2c; font-weight: bold; } td.fail { color: #b00020; font-weight: bold; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.caveat { background: #fff7e0; border-left: 4px solid #e0a800; padding: 0.4em 0.8em; }
.figure { margin: 1em 0; }
"""

_RUN_ROWS = (("mean_N", "mean contact force", "N"), ("std_N", "standard deviation", "N"),
             ("stat_max_N", "statistical maximum (Fm + 3 sigma)", "N"),
             ("stat_min_N", "statistical minimum (Fm - 3 sigma)", "N"),
             ("max_N", "actual maximum", "N"), ("min_N", "actual minimum", "N"),
             ("max_uplift_support_mm", "largest uplift at a support", "mm"),
             ("contact_loss_pct", "contact loss", "%"),
             ("sigma_over_mean", "sigma / Fm", "-"))


def _cell(value: Any, digits: int = 2) -> str:
    if isinstance(value, bool) or value is None or not isinstance(value, int | float):
        return f"<td>{html.escape(str(value))}</td>"
    return f'<td data-value="{float(value)!r}">{value:.{digits}f}</td>'


def _verdict(passed: bool) -> str:
    return f'<td class="{"pass" if passed else "fail"}">{"pass" if passed else "FAIL"}</td>'


def _criteria_table(verdicts: list[Verdict], table_id: str) -> str:
    """The criteria (:mod:`pantocat.signals.criteria`) as a table: criterion, value (full value
    in ``data-value``, shown with the digits that decide), verdict, failing runs, source; then
    the overall verdict."""
    rows = []
    for v in verdicts:
        shown = v.text.split(":")[0]
        value = (f'<td data-value="{v.value!r}">{html.escape(shown)}</td>'
                 if v.value is not None else "<td>n/a</td>")
        failed = ", ".join(str(f) for f in v.failed)
        rows.append(f'<tr data-criterion="{v.key}"><td>{html.escape(v.criterion)}</td>{value}'
                    f"{_verdict(v.passed)}<td>{html.escape(failed)}</td>"
                    f"<td>{html.escape(v.source)}</td></tr>")
    verdict = overall(verdicts)
    return (f'<table id="{table_id}" data-verdict="{verdict}"><tr><th>criterion</th>'
            "<th>value</th><th>verdict</th><th>failing runs</th><th>source</th></tr>"
            + "".join(rows) + f"<tr><td>overall</td><td></td>{_verdict(verdict == 'pass')}"
            "<td></td><td></td></tr></table>")


def _figures_html(figures: list[Any]) -> str:
    require("plotly", "the HTML report")
    import plotly.io  # third-party and heavy: only when a page is made

    parts = []
    for figure in figures:
        parts.append(f'<div class="figure" data-figure="{figure.key}">'
                     + plotly.io.to_html(to_plotly(figure), full_html=False,
                                         include_plotlyjs=False, div_id=f"fig-{figure.key}",
                                         config={"responsive": True})
                     + "</div>")
    return "\n".join(parts)


def plotly_script_name() -> str:
    """The file name of plotly's JavaScript beside a report page (one per plotly version)."""
    import plotly

    return f"plotly-{plotly.__version__}.min.js"


def _page(title: str, body: str, standalone: bool = False) -> str:
    """The page; plotly's JavaScript (4.8 MB) embedded when ``standalone``, else loaded from
    :func:`plotly_script_name` beside the page (:func:`write_report` writes it there), which
    keeps the page itself small and still works offline."""
    if standalone:
        from plotly.offline import get_plotlyjs

        script = f"<script type=\"text/javascript\">{get_plotlyjs()}</script>"
    else:
        script = f'<script type="text/javascript" src="{plotly_script_name()}"></script>'
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style>"
            f"{script}</head><body>{body}</body></html>\n")


def _png_html(path: Path, key: str, alt: str) -> str:
    """A PNG embedded in the page (base64)."""
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<div class="figure" data-figure="{key}"><img alt="{html.escape(alt)}" '
            f'style="max-width:100%" src="data:image/png;base64,{data}"></div>')


def _catalog_entries_of(case: Any) -> list[Any]:
    """The catalog entries whose names match the case's title, catenary or pantograph."""

    found = []
    for entry in catalog.entries().values():
        data = entry.data
        if entry.kind == "case" and data.get("title") == case.title and case.title:
            found.append(entry)
        elif entry.kind == "catenary" and data.get("name") == case.catenary.name:
            found.append(entry)
        elif entry.kind == "pantograph" and data.get("name") == case.pantograph.name:
            found.append(entry)
    return found


def _run_settings(result: Any, case: Any, stats: dict[str, Any]) -> str:
    """What produced the run: pantocat's version, the date, the discretization, the integrator
    and the filter (table ``run-settings``)."""
    history = str(result.attrs.get("history", ""))
    date = history.split(" ")[0] if history else "not recorded"
    run, st = case.run, case.statistics
    integrator = (f"Newmark (beta {run.newmark_beta:g}, gamma {run.newmark_gamma:g})"
                  if run.integrator == "newmark" else f"HHT-alpha (alpha {run.hht_alpha:g})")
    rows = (("pantocat version", result.attrs.get("pantocat_version", "?")),
            ("simulated on", date),
            ("time step dt", f"{run.time_step:g} s"),
            ("recorded every", f"{run.record_every * run.time_step:g} s"),
            ("largest element length", f"{run.element_length:g} m"),
            ("integrator", integrator),
            ("contact stiffness", f"{run.contact_stiffness:g} N/m"),
            ("filter", f"Butterworth low-pass, order {st.filter_order}, -3 dB at "
                       f"{st.filter_cutoff:g} Hz, "
                       f"{'zero phase' if st.filter_zero_phase else 'causal'} (EN 50317)"),
            ("degrees of freedom", f"{result.attrs.get('n_dofs', '?')}"),
            *((("simulated line", domain_line(stats["domain"])),) if stats.get("domain")
              else ()),
            ("wall time", f"{stats.get('wall_s', 0):.2f} s for {stats.get('simulated_s', 0):g} "
                          "s simulated"))
    return ('<table id="run-settings">' + "".join(
        f'<tr data-setting="{html.escape(k)}"><td>{html.escape(k)}</td>'
        f"<td>{html.escape(str(v))}</td></tr>" for k, v in rows) + "</table>")


def _dropper_html(result: Any) -> str:
    """The dropper schedule (table ``dropper-schedule``), or a note for an older result."""
    try:
        table = dropper_schedule(result)
    except ResultFileError:
        return "<p>This result holds no dropper schedule (written by an older pantocat).</p>"
    head = ("<tr><th>span</th><th>dropper</th><th>position [m]</th><th>wire</th>"
            "<th>unstretched length [m]</th><th>installed length [m]</th>"
            "<th>preload [N]</th></tr>")
    rows = "".join(
        f'<tr data-dropper="{k}"><td>{int(r.span)}</td><td>{int(r.dropper)}</td>'
        + _cell(float(r.position_m), 3) + f"<td>{int(r.wire)}</td>"
        + _cell(float(r.unstretched_length_m), 4) + _cell(float(r.installed_length_m), 4)
        + _cell(float(r.preload_N), 2) + "</tr>"
        for k, r in enumerate(table.itertuples()))
    return (f"<p>{len(table)} droppers from the form finding (SIA eq 12-13), also in "
            f"<code>{DROPPER_SCHEDULE_FILE}</code>; installed length = unstretched length + "
            "preload / dropper stiffness.</p><details><summary>dropper schedule</summary>"
            f'<table id="dropper-schedule">{head}{rows}</table></details>')


def _without_domain(case: Case) -> Case:
    """``case`` with ``run.domain`` unset (how much of the line is simulated is not part of
    the model the EN 50318 ranges judge)."""
    return replace(case, {"run.domain": None})


def run_page(directory: Path, standalone: bool = False) -> str:
    """The HTML page of a result directory (``standalone``: plotly's JavaScript embedded)."""
    result = read_dataset(directory)
    try:
        stats = json.loads((directory / STATISTICS_FILE).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise CaseError("directory", str(directory), f"a result directory with a readable "
                        f"{STATISTICS_FILE} ({type(exc).__name__})") from None
    case = case_from_dict(tomllib.loads(result.attrs["case_toml"]))
    entries = _catalog_entries_of(case)
    speed = round(case.run.speed_kmh)
    # the ranges judge the reference model itself (the catalog case at 250 or 300 km/h), not a
    # case that merely starts from it; the simulated domain (run.domain) is not the model
    reference = (speed in en50318.SPEEDS_KMH and abs(case.run.speed_kmh - speed) < 1e-9
                 and _without_domain(case) == _without_domain(reference_case(speed)))
    ranges = en50318.acceptance_ranges()[speed] if reference else {}
    rows = []
    for key, label, unit in _RUN_ROWS:
        value = stats.get(key)
        cells = (f"<td>{html.escape(label)}</td>"
                 f"{_cell(value, 4 if key == 'sigma_over_mean' else 2)}<td>{unit}</td>")
        if key in ranges and isinstance(value, int | float):
            lo, hi = ranges[key]
            passed = lo - en50318.RESOLUTION <= value <= hi + en50318.RESOLUTION
            cells += f"<td>{lo:g} .. {hi:g}</td>{_verdict(passed)}"
        else:
            cells += "<td></td><td></td>"
        rows.append(f'<tr data-key="{key}">{cells}</tr>')
    criteria_rows = _criteria_table(run_verdicts(stats, case.statistics), "criteria")
    caveats = "".join(
        f'<div class="caveat"><b>{html.escape(e.name)}</b> ({e.kind}): {html.escape(e.status)}'
        + "".join(f"<br>{html.escape(c)}" for c in (*e.caveats, *e.assumptions)) + "</div>"
        for e in entries) or "<p>No catalog entry matches this case's names.</p>"
    title = f"pantocat report: {case.title or directory.name}"
    body = (
        f"<h1>{html.escape(title)}</h1>"
        f"<p>{case.run.speed_kmh:g} km/h, evaluated section {stats['section_from_m']:g} to "
        f"{stats['section_to_m']:g} m, {stats.get('simulated_s', 0):g} s simulated; "
        f"contact force low-passed at {case.statistics.filter_cutoff:g} Hz "
        f"({'zero phase' if case.statistics.filter_zero_phase else 'causal'}). "
        f"Source: <code>{html.escape(str(directory))}</code>.</p>"
        "<h2>Run</h2>" + _run_settings(result, case, stats)
        + "<h2>Statistics</h2>"
        + ("<p>EN 50318:2002 acceptance ranges of the reference model at this speed.</p>"
           if reference else "<p>Not the EN 50318 reference case at 250 or 300 km/h: no "
           "acceptance ranges apply.</p>")
        + '<table id="statistics"><tr><th>quantity</th><th>value</th><th>unit</th>'
        "<th>EN 50318 range</th><th>verdict</th></tr>" + "".join(rows) + "</table>"
        "<h2>Criteria</h2>" + criteria_rows
        + "<h2>Plots</h2><p>Lines are decimated for the page (the minimum and maximum of "
        f"each of at most {MAX_POINTS // 2} buckets); the full record is in "
        "<code>result.nc</code>.</p>"
        + _figures_html(run_figures(result, case.statistics, case.run.speed_kmh))
        + "<h2>Dropper schedule</h2>" + _dropper_html(result)
        + "<h2>Catalog caveats</h2>" + caveats
        + "<h2>The case</h2><details><summary>normalized case file (TOML)</summary><pre>"
        + html.escape(dump_case(case)) + "</pre></details>")
    return _page(title, body, standalone)


def _speed_sweep_html(report: dict[str, dict[str, Any]], limits: Any) -> str:
    """The speed-sweep certification figure (Vo Van 2014 §5, Fig 9-10;
    :func:`pantocat.plotting.figures.plot_speed_sweep`) as an embedded PNG; empty with fewer
    than two speeds."""
    with tempfile.TemporaryDirectory() as temporary:
        path = plot_speed_sweep(report, limits, Path(temporary))
        if path is None:
            return ""
        return ("<h2>Virtual certification against speed</h2><p>Fm and Fm - 3 sigma per design "
                "point with their spread over the samples and the mean-force limit curves; "
                "below, sigma / Fm (Vo Van 2014 §5, Fig 9-10).</p>"
                + _png_html(path, "speed_sweep", "speed sweep"))


def campaign_page(directory: Path, standalone: bool = False) -> str:
    """The HTML page of a campaign directory (``standalone``: plotly's JavaScript embedded)."""
    store = CampaignStore(directory)
    campaign, base = store.campaign, store.base
    report = campaign_report(store)
    header = ("<tr><th>design point</th><th>km/h</th><th>samples</th><th>failed</th>"
              + "".join(f"<th>{k}</th>" for k in CRITERIA)
              + "<th>Fm [N]</th><th>Fm - 3 sigma, min [N]</th><th>limits</th>"
              "<th>verdict</th></tr>")
    rows = []
    for name, entry in report.items():
        cells = (f"<td>{html.escape(name)}</td>{_cell(entry['speed_kmh'], 1)}"
                 f"<td>{entry['samples']}</td><td>{entry['failed']}</td>")
        cells += "".join(_cell(entry.get(k), 4) for k in CRITERIA)
        if "Fm_N" in entry:
            cells += (_cell(entry["Fm_N"]["mean"], 1)
                      + _cell(entry["Fm_minus_3sigma_N"]["min"], 1)
                      + _verdict(bool(entry["within_limits"])))
        if "verdict" in entry:
            cells += _verdict(entry["verdict"] == "pass")
        rows.append(f'<tr data-point="{html.escape(name)}">{cells}</tr>')
    verdict_html = "".join(
        f'<h3>{html.escape(name)}</h3>'
        + _criteria_table(from_json(entry["criteria"]), f"criteria-{html.escape(name)}")
        for name, entry in report.items() if "criteria" in entry)
    tracks = {name: e["track"] for name, e in report.items() if "track" in e}
    track_html = ""
    if tracks:
        labels = ("displacement range [mm]", "displacement sigma [mm]", "force max [N]",
                  "force min [N]", "force sigma [N]")
        head = ("<tr><th>design point</th><th>class</th>"
                + "".join(f"<th>{x}: median</th><th>change</th>" for x in labels)
                + "<th>dynamic / static wheel load</th><th>linear contact</th></tr>")
        lines = []
        for name, track in tracks.items():
            cells = f"<td>{html.escape(name)}</td><td>{track['track_class']}</td>"
            for key in TRACK_QUANTITIES:
                box = track[key]
                change = box.get("median_change")
                cells += _cell(box["median"]) + (
                    f'<td data-value="{change!r}">{100 * change:+.1f} %</td>'
                    if change is not None else "<td></td>")
            cells += _cell(track["wheel_load_ratio_max"]) + _verdict(
                bool(track["linear_contact_holds"]))
            lines.append(f'<tr data-track="{html.escape(name)}">{cells}</tr>')
        track_html = ("<h2>Track irregularity (Carnicero 2012)</h2><p>Median over the samples of "
                      "each design point, and its change from the run without track "
                      "irregularity; the linear wheel-rail model holds while the dynamic "
                      "wheel load stays below the static one.</p>"
                      '<table id="track">' + head + "".join(lines) + "</table>")
    title = f"pantocat campaign report: {directory.name}"
    body = (
        f"<h1>{html.escape(title)}</h1>"
        f"<p>{campaign.samples} samples per design point of <code>"
        f"{html.escape(campaign.case)}</code>, irregularity "
        f"<code>{campaign.irregularity.kind}</code>, root seed {campaign.seed}. S1, S2 in N; "
        "S3, Min3, Max3, M3, Mnom are sigma / Fm (Vo Van 2014 Table 1); limits: every sample's Fm "
        "within the mean-force limit curves and Fm - 3 sigma > 0.</p>"
        '<h2>Summary</h2><table id="campaign">' + header + "".join(rows) + "</table>"
        + "<h2>Criteria</h2><p>Per design point, over every sample and the nominal run "
        "(pantocat.signals.criteria, the same criteria as a run's report): the worst run's "
        "value and the runs that fail.</p>" + verdict_html
        + track_html
        + _speed_sweep_html(report, campaign.mean_force_limits)
        + "<h2>Plots</h2>" + _figures_html(campaign_figures_data(store.point_rows()))
        + "<h2>The campaign</h2><details><summary>campaign and base case (JSON)</summary><pre>"
        + html.escape(json.dumps({"campaign": campaign.model_dump(mode="json"),
                                  "case": base.model_dump(mode="json")}, indent=1))
        + "</pre></details>")
    return _page(title, body, standalone)


def write_report(directory: Path | str, output: Path | str | None = None, *,
                 standalone: bool = False) -> Path:
    """Write the HTML page of a result or campaign directory (atomically) and return it.

    Parameters
    ----------
    directory
        A result directory (``result.nc``) or a campaign directory (``campaign.json``).
    output
        The page; default ``DIR/report.html``.
    standalone
        Embed plotly's JavaScript (4.8 MB) in the page; by default it is written once beside
        the page (:func:`plotly_script_name`), so that the page stays below 1.5 MB and still
        works offline.

    Returns
    -------
    pathlib.Path
        The page written.

    Raises
    ------
    CaseError
        When ``directory`` is neither a result nor a campaign directory, or ``output`` is one
        of the directory's files other than an HTML page (no command writes over its own
        input: ``-o DIR/result.nc`` is refused).
    """
    directory = Path(directory)
    if output is not None:
        _check_not_an_input(directory, Path(output))
    if (directory / "result.nc").is_file():
        text = run_page(directory, standalone)
    elif (directory / "campaign.json").is_file():
        text = campaign_page(directory, standalone)
    else:
        raise CaseError("directory", str(directory), "a result directory (result.nc) or a "
                        "campaign directory (campaign.json)")
    target = Path(output) if output is not None else directory / REPORT_FILE
    target.parent.mkdir(parents=True, exist_ok=True)
    if not standalone:
        from plotly.offline import get_plotlyjs

        script = target.parent / plotly_script_name()
        code = get_plotlyjs()
        if not script.is_file() or script.stat().st_size != len(code.encode("utf-8")):
            write_text_atomic(script, code)
    write_text_atomic(target, text)
    return target


def _check_not_an_input(directory: Path, output: Path) -> None:
    target, source = output.resolve(), directory.resolve()
    if target == source or (source in target.parents and target.exists()
                            and (target.is_dir() or target.suffix.lower() not in (".html",
                                                                                  ".htm"))):
        raise CaseError("output", str(output), f"must not be one of the inputs in {directory} "
                        "(a new file there, or an HTML page): the report never writes over its "
                        "input")


def write_figures(directory: Path | str, formats: tuple[str, ...] = ("png", "svg")
                  ) -> list[Path]:
    """The page's figures drawn by matplotlib into ``DIR/figures`` (for papers)."""
    directory = Path(directory)
    if (directory / "result.nc").is_file():
        result = read_dataset(directory)
        case = case_from_dict(tomllib.loads(result.attrs["case_toml"]))
        figures = run_figures(result, case.statistics, case.run.speed_kmh)
    else:
        figures = campaign_figures_data(CampaignStore(directory).point_rows())
    return [to_matplotlib(f, directory / "figures" / f"{f.key}.{fmt}") for f in figures
            for fmt in formats]
