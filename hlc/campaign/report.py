"""``hlc campaign report DIR``: turn a campaign folder into summary.csv, plots and one HTML page.

What engineers look at after a campaign (reference/highlift.md §4) is a table of key figures and
pass/fail checks per case (temperature × value type × procedure) and time histories of a few
signals overlaid across cases (e.g. drive torque at −55 / +20 °C). This module writes:

- ``summary.csv``: one row per case (name, status, temperature, value_type, every figure, every
  check as PASS/FAIL), for spreadsheets and diffs between campaigns;
- ``<plot>.png`` for each ``report.plots`` entry of campaign.json, byte-reproducible (fixed size
  and dpi, matplotlib's default style, no software/date metadata) so a re-run report diffs clean;
- ``report.html``: self-contained (the PNGs are embedded as data URIs, no external assets), with
  relative links to each case's files, so the folder can be zipped and mailed as it is.

The report only reads the folder (see `hlc.campaign.results` for the contract). A broken manifest,
campaign.json or summary.json is a `ReportError`; a problem confined to one plot line (a missing
signal or result file) becomes a warning printed in the report instead, because a partial report
of a long campaign is still worth reading.
"""

from __future__ import annotations

import base64
import csv
import fnmatch
import io
import os
import re
import string
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

import jinja2
from matplotlib import style as mpl_style
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hlc.campaign.results import (
    Campaign, CaseResult, Check, ReportError, column, is_finite_number, load_campaign,
    read_result_csv,
)

__all__ = ["ReportError", "write_report", "read_result_csv", "load_campaign", "PlotSpec"]

TEMPLATE = "report_template.html.j2"
FIG_SIZE = (8.0, 4.5)  # inches; with DPI gives 800 × 450 px images
DPI = 100
# Files of a case that the report links to, when present (never read: they can be large).
CASE_FILES = ("result.csv", "result.mat", "log.txt", "params.json", "case.json", "summary.json",
              "run.sh")
_PLOT_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


# ---------------------------------------------------------------------------------------------
# Plot specifications


@dataclass(frozen=True)
class PlotSpec:
    """One ``report.plots`` entry of campaign.json, validated."""

    name: str
    title: str
    y: tuple[str, ...]
    cases: tuple[str, ...]  # fnmatch globs on case names
    normalize: float | None
    ylabel: str
    xlabel: str
    label: str  # str.format template over the case object's fields


def _str_list(value: Any, path: Path, where: str) -> tuple[str, ...]:
    """A string or a list of strings (a lone string is the common one-signal case)."""
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and value and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ReportError(path, f"{where} must be a string or a non-empty list of strings")


def _optional_str(plot: dict[str, Any], key: str, default: str, path: Path, where: str) -> str:
    value = plot.get(key)
    if value is None:
        return default
    if not isinstance(value, str):
        raise ReportError(path, f"{where}.{key} must be a string")
    return value


def plot_specs(campaign: Campaign) -> list[PlotSpec]:
    """Validate ``report.plots``: names become file names, so they are restricted and unique."""
    path = campaign.root / "campaign.json"
    plots = campaign.spec.get("report", {}).get("plots", [])
    if not isinstance(plots, list):
        raise ReportError(path, "key 'report.plots' must be a list")
    specs: list[PlotSpec] = []
    for i, plot in enumerate(plots):
        where = f"report.plots[{i}]"
        if not isinstance(plot, dict):
            raise ReportError(path, f"{where} must be an object")
        name = plot.get("name")
        if not isinstance(name, str) or not _PLOT_NAME.fullmatch(name):
            raise ReportError(path, f"{where}.name {name!r} must be a file name of letters, "
                                    "digits, '_', '.' and '-'")
        if any(s.name == name for s in specs):
            raise ReportError(path, f"{where}.name {name!r} is used by two plots")
        if "y" not in plot:
            raise ReportError(path, f"{where} has no 'y' signals")
        normalize = plot.get("normalize")
        if normalize is not None and (not is_finite_number(normalize) or normalize == 0):
            raise ReportError(path, f"{where}.normalize must be a non-zero number or null")
        y = _str_list(plot["y"], path, f"{where}.y")
        specs.append(PlotSpec(
            name=name, title=_optional_str(plot, "title", name, path, where), y=y,
            cases=_str_list(plot.get("cases", "*"), path, f"{where}.cases"),
            normalize=None if normalize is None else float(normalize),
            ylabel=_optional_str(plot, "ylabel", _default_ylabel(y, normalize), path, where),
            xlabel=_optional_str(plot, "xlabel", "time [s]", path, where),
            label=_optional_str(plot, "label", "{name}", path, where)))
    return specs


def _default_ylabel(y: tuple[str, ...], normalize: Any) -> str:
    text = ", ".join(y)
    return f"{text} / {normalize:g}" if is_finite_number(normalize) else text


def matching_cases(campaign: Campaign, globs: tuple[str, ...]) -> list[CaseResult]:
    """Cases whose name matches any glob, in campaign order (case-sensitive on every OS)."""
    return [c for c in campaign.cases if any(fnmatch.fnmatchcase(c.name, g) for g in globs)]


# ---------------------------------------------------------------------------------------------
# Plots


@dataclass
class PlotOutput:
    """A written plot: its spec, PNG file, how many lines it drew and its base64 text."""

    spec: PlotSpec
    path: Path
    lines: int
    data_uri: str = ""


@dataclass
class _Results:
    """Result CSVs read on demand, once per case; unreadable ones are remembered as warnings."""

    campaign: Campaign
    warnings: list[str]
    cache: dict[str, tuple[list[str], Any] | None] = field(default_factory=dict)

    def get(self, case: CaseResult) -> tuple[list[str], Any] | None:
        if case.name not in self.cache:
            self.cache[case.name] = self._load(case)
        return self.cache[case.name]

    def _load(self, case: CaseResult) -> tuple[list[str], Any] | None:
        if case.status == "pending":
            return None  # no results yet: the incomplete banner already says so
        path = self.campaign.case_dir(case.name) / "result.csv"
        try:
            return read_result_csv(path)
        except ReportError as exc:
            self.warnings.append(f"case {case.name}: {exc.message} "
                                 f"(cases/{case.name}/result.csv); it is left out of every plot")
            return None


def _legend_label(spec: PlotSpec, case: CaseResult, signal: str,
                  warnings: list[str]) -> str:
    """Format the plot's label template with the case's fields; fall back to the case name."""
    fields = {"name": case.name, **case.spec}
    try:
        label = string.Formatter().vformat(spec.label, (), fields)
    except (KeyError, IndexError, ValueError, AttributeError) as exc:
        warnings.append(f"plot {spec.name}: label {spec.label!r} cannot be formatted for case "
                        f"{case.name} ({type(exc).__name__}: {exc}); the case name is used")
        label = case.name
    if len(spec.y) > 1:
        label = f"{label}: {signal}"
    if case.status == "failed":
        label += " (failed)"
    return label


def _draw_lines(ax: Any, spec: PlotSpec, campaign: Campaign, results: _Results,
                warnings: list[str]) -> int:
    """One line per matching case × y signal; missing signals are warnings, not errors."""
    count = 0
    for case in matching_cases(campaign, spec.cases):
        result = results.get(case)
        if result is None:
            continue
        names, data = result
        for signal in spec.y:
            values = column(names, data, signal)
            if values is None:
                warnings.append(f"plot {spec.name}: signal {signal} is not in the result of "
                                f"case {case.name}; that line is left out")
                continue
            if spec.normalize is not None:
                values = values / spec.normalize
            ax.plot(data[:, 0], values, label=_legend_label(spec, case, signal, warnings),
                    linestyle="--" if case.status == "failed" else "-", linewidth=1.2)
            count += 1
    return count


def render_plot(campaign: Campaign, spec: PlotSpec, path: Path, results: _Results,
                warnings: list[str]) -> PlotOutput:
    """Draw one plot to a PNG whose bytes depend only on the data (see `_save_png`)."""
    with mpl_style.context("default"):
        fig = Figure(figsize=FIG_SIZE, dpi=DPI)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        lines = _draw_lines(ax, spec, campaign, results, warnings)
        ax.set_title(spec.title)
        ax.set_xlabel(spec.xlabel)
        ax.set_ylabel(spec.ylabel)
        ax.grid(True, linewidth=0.5, alpha=0.5)
        if lines:
            ax.legend(fontsize="small", loc="best", ncols=1 + (lines - 1) // 12)
        else:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
            warnings.append(f"plot {spec.name}: no line to draw (no matching case has the "
                            f"signals {', '.join(spec.y)})")
        fig.tight_layout()
        png = _save_png(fig)
    path.write_bytes(png)
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    return PlotOutput(spec=spec, path=path, lines=lines, data_uri=uri)


def _save_png(fig: Figure) -> bytes:
    """PNG bytes without the 'Software' text chunk (the matplotlib version) or any date."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# summary.csv


def _ordered_union(lists: list[list[str]]) -> list[str]:
    """Names in first-seen order over all cases, so columns follow the campaign's order."""
    seen: dict[str, None] = {}
    for names in lists:
        seen.update(dict.fromkeys(names))
    return list(seen)


def _figure_names(campaign: Campaign) -> list[str]:
    return _ordered_union([list(c.figures) for c in campaign.cases])


def _check_names(campaign: Campaign) -> list[str]:
    return _ordered_union([[k.name for k in c.checks] for c in campaign.cases])


def _csv_number(value: float | None) -> str:
    """Exact text of a figure (repr round-trips), empty when the case has no such figure."""
    if value is None:
        return ""
    return str(value) if isinstance(value, int) else repr(float(value))


def _check_of(case: CaseResult, name: str) -> Check | None:
    return next((k for k in case.checks if k.name == name), None)


def _verdict(check: Check | None) -> str:
    return "" if check is None else ("PASS" if check.passed else "FAIL")


def write_summary_csv(campaign: Campaign, path: Path) -> None:
    """One row per case; check columns are headed ``check: NAME`` so they never clash with
    a figure of the same name."""
    figures, checks = _figure_names(campaign), _check_names(campaign)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(["name", "status", "temperature", "value_type", *figures,
                         *(f"check: {n}" for n in checks)])
        for case in campaign.cases:
            writer.writerow([
                case.name, case.status, _csv_field(case.spec.get("temperature")),
                _csv_field(case.spec.get("value_type")),
                *(_csv_number(case.figures.get(f)) for f in figures),
                *(_verdict(_check_of(case, n)) for n in checks)])


def _csv_field(value: Any) -> str:
    return "" if value is None else str(value)


# ---------------------------------------------------------------------------------------------
# report.html


def _fmt(value: Any) -> str:
    """Short display form of a number (6 significant digits); empty for None."""
    if value is None:
        return ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    return str(value) if isinstance(value, int) else f"{value:.6g}"


def _check_detail(check: Check) -> str:
    """``341.2 N.m <= 400 N.m`` (or what of it is known), the tooltip and the detail row."""
    unit = f" {check.unit}" if check.unit else ""
    value = f"{_fmt(check.value)}{unit}" if check.value is not None else "no value"
    if check.limit is None:
        return value
    return f"{value} {check.op or 'vs'} {_fmt(check.limit)}{unit}"


def _rel_url(target: Path, out_dir: Path) -> str:
    """URL of ``target`` relative to the report folder (``../cases/x/result.csv`` by default)."""
    rel = os.path.relpath(target.resolve(), out_dir.resolve())
    return quote(Path(rel).as_posix())


def _case_row(campaign: Campaign, case: CaseResult, figures: list[str], checks: list[str],
              out_dir: Path) -> dict[str, Any]:
    """Everything one table row shows; all text is escaped by the template."""
    case_dir = campaign.case_dir(case.name)
    cells = []
    for name in checks:
        check = _check_of(case, name)
        cells.append({"verdict": _verdict(check),
                      "detail": "" if check is None else _check_detail(check)})
    return {
        "name": case.name, "description": str(case.spec.get("description") or ""),
        "procedure": _csv_field(case.spec.get("procedure")),
        "temperature": _fmt(case.spec.get("temperature")),
        "value_type": _csv_field(case.spec.get("value_type")),
        "status": case.status, "exit_code": _fmt(case.exit_code),
        "wall_time": "" if case.wall_time is None else f"{case.wall_time:.2f}",
        "passed": case.passed,
        "figures": [_fmt(case.figures.get(f)) for f in figures], "checks": cells,
        "links": [{"name": f, "url": _rel_url(case_dir / f, out_dir)}
                  for f in CASE_FILES if (case_dir / f).is_file()],
    }


def _counts(campaign: Campaign) -> dict[str, int]:
    """Overall numbers for the header: cases by outcome, and checks passed/failed."""
    cases = campaign.cases
    all_checks = [k for c in cases for k in c.checks]
    return {
        "cases": len(cases),
        "passed": sum(c.passed for c in cases),
        "failed": sum(c.status != "pending" and not c.passed for c in cases),
        "run_failed": sum(c.status == "failed" for c in cases),
        "pending": sum(c.status == "pending" for c in cases),
        "checks_passed": sum(k.passed for k in all_checks),
        "checks_failed": sum(not k.passed for k in all_checks),
    }


def _inputs(campaign: Campaign, out_dir: Path) -> list[dict[str, str]]:
    """The recorded input copies with their hashes (linked when the copy is in the folder)."""
    inputs = campaign.manifest.get("inputs") or {}
    if not isinstance(inputs, dict):
        return []
    rows = []
    for rel, digest in sorted(inputs.items()):
        target = campaign.root / rel
        url = _rel_url(target, out_dir) if target.is_file() else ""
        rows.append({"path": str(rel), "sha256": str(digest), "url": url})
    return rows


def _timings(campaign: Campaign) -> list[dict[str, str]]:
    timings = campaign.manifest.get("timings") or {}
    if not isinstance(timings, dict):
        return []
    return [{"name": str(k), "value": _fmt(v)} for k, v in timings.items()]


def _html_context(campaign: Campaign, plots: list[PlotOutput], warnings: list[str],
                  out_dir: Path) -> dict[str, Any]:
    figures, checks = _figure_names(campaign), _check_names(campaign)
    m = campaign.manifest
    counts = _counts(campaign)
    verdict = ("INCOMPLETE" if not campaign.complete
               else "PASS" if counts["passed"] == counts["cases"] else "FAIL")
    failed_checks = [{"case": c.name, "check": k.name, "detail": _check_detail(k)}
                     for c in campaign.cases for k in c.checks if not k.passed]
    return {
        "name": campaign.name, "complete": campaign.complete, "verdict": verdict,
        "versions": {"hlc": str(m.get("hlc") or "unknown"),
                     "compiler": str(m.get("compiler") or "unknown"),
                     "sundials": str(m.get("sundials") or "unknown")},
        "created": str(m.get("created") or ""), "counts": counts,
        "figures": figures, "checks": checks,
        "rows": [_case_row(campaign, c, figures, checks, out_dir) for c in campaign.cases],
        "failed_checks": failed_checks,
        "plots": [{"name": p.spec.name, "title": p.spec.title, "file": p.path.name,
                   "uri": p.data_uri, "lines": p.lines} for p in plots],
        "warnings": warnings, "inputs": _inputs(campaign, out_dir), "timings": _timings(campaign),
    }


def _environment() -> jinja2.Environment:
    """Autoescape everything (case texts come from user files) and fail on any typo'd name."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(Path(__file__).parent)),
        autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True)


def render_html(context: dict[str, Any]) -> str:
    return _environment().get_template(TEMPLATE).render(**context)


# ---------------------------------------------------------------------------------------------
# Entry point


def write_report(campaign_dir: Path, out_dir: Path | None = None) -> Path:
    """Write summary.csv, one PNG per plot and report.html into ``out_dir`` (default
    ``DIR/report``); return the path of report.html. Raises `ReportError` on a bad folder."""
    campaign_dir = Path(campaign_dir)
    campaign = load_campaign(campaign_dir)
    specs = plot_specs(campaign)
    out = Path(out_dir) if out_dir is not None else campaign_dir / "report"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(out, f"cannot create the report folder: {exc.strerror or exc}") from None
    warnings: list[str] = []
    results = _Results(campaign, warnings)
    plots = [render_plot(campaign, s, out / f"{s.name}.png", results, warnings) for s in specs]
    write_summary_csv(campaign, out / "summary.csv")
    html = out / "report.html"
    html.write_text(render_html(_html_context(campaign, plots, warnings, out)), encoding="utf-8")
    return html
