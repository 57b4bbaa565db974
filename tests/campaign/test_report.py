"""`hlc campaign report`: summary.csv, reproducible plots and a self-contained, escaped HTML page
from a synthetic campaign folder (tests/campaign/conftest.py)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from hlc.campaign.report import ReportError, read_result_csv, write_report

from .conftest import CASES, EVIL, PLOTS

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

EXPECTED_SUMMARY = """\
name,status,temperature,value_type,max_drive_torque,extension_time,check: max drive torque,check: asymmetry
ext_m55_nominal,ok,-55,nominal,341.2,27.5,PASS,PASS
ext_p20_nominal,ok,20,nominal,450.0,26.0,FAIL,PASS
ext_p20_max,failed,20,max,120.5,,,
ret_p20_nominal,ok,20,nominal,30,,,PASS
"""


class _Dom(HTMLParser):
    """Collects the case rows and plot images of a report page (source or browser DOM)."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[dict[str, str | None]] = []
        self.images: list[dict[str, str | None]] = []
        self.status: dict[str, str | None] = {}

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "tr" and "case" in (a.get("class") or "").split():
            self.rows.append(a)
        elif tag == "img" and "plot" in (a.get("class") or "").split():
            self.images.append(a)
        elif a.get("id") == "image-status":
            self.status = a


def _dom(text: str) -> _Dom:
    dom = _Dom()
    dom.feed(text)
    return dom


@pytest.fixture
def report(campaign_dir: Path) -> Path:
    return write_report(campaign_dir)


# ---------------------------------------------------------------------------------------------
# Output files


def test_writes_the_report_folder(campaign_dir: Path, report: Path):
    assert report == campaign_dir / "report" / "report.html"
    names = sorted(p.name for p in report.parent.iterdir())
    assert names == ["drive_torque.png", "report.html", "retraction.png", "summary.csv"]


def test_summary_csv_has_one_row_per_case(report: Path):
    assert (report.parent / "summary.csv").read_text() == EXPECTED_SUMMARY


def test_pngs_are_valid_and_byte_reproducible(campaign_dir: Path, report: Path):
    first = {p["name"]: (report.parent / f"{p['name']}.png").read_bytes() for p in PLOTS}
    first_html = report.read_bytes()
    write_report(campaign_dir)
    for name, data in first.items():
        assert data.startswith(PNG_SIGNATURE), name
        assert b"matplotlib" not in data.lower(), "version metadata makes PNGs differ"
        assert (report.parent / f"{name}.png").read_bytes() == data, name
    assert report.read_bytes() == first_html


# ---------------------------------------------------------------------------------------------
# report.html


def test_html_escapes_case_texts(report: Path):
    html = report.read_text()
    assert EVIL not in html
    assert "&lt;script&gt;alert(&#34;pwned&#34;)&lt;/script&gt; &amp; cold soak" in html
    assert html.count("<script") == 1  # only the report's own image check


def test_html_has_a_row_per_case_with_status_and_checks(report: Path):
    html = report.read_text()
    dom = _dom(html)
    assert [r["data-case"] for r in dom.rows] == [c["name"] for c in CASES]
    assert [r["data-status"] for r in dom.rows] == ["ok", "ok", "failed", "ok"]
    assert [r["data-passed"] for r in dom.rows] == ["yes", "no", "no", "yes"]
    assert 'class="case failed"' in html  # red row
    assert '<td class="num">3</td>' in html  # its exit code
    assert '<td class="FAIL" title="450 N.m &lt;= 400 N.m">FAIL</td>' in html
    assert "FAIL: 2 of 4 cases passed, 2 failed (1 run did not finish); " \
           "checks: 4 passed, 1 failed." in html
    assert 'href="../cases/ext_m55_nominal/result.csv"' in html
    assert 'href="../inputs/campaign.toml"' in html


def test_html_header_shows_versions_and_no_incomplete_flag(report: Path):
    html = report.read_text()
    for text in ("Campaign lrx350_tp01", "gcc 12.2.0", "<td>6.4.1</td>", "<td>0.1.0</td>"):
        assert text in html
    assert "INCOMPLETE" not in html


def test_html_embeds_each_plot_as_a_data_uri(report: Path):
    html = report.read_text()
    assert html.count('src="data:image/png;base64,') == len(PLOTS)
    dom = _dom(html)
    for img, plot in zip(dom.images, PLOTS, strict=True):
        payload = (img["src"] or "").removeprefix("data:image/png;base64,")
        assert base64.b64decode(payload) == (report.parent / f"{plot['name']}.png").read_bytes()


def test_missing_signal_is_a_warning_not_an_error(report: Path):
    html = report.read_text()
    assert "plot retraction: signal pcu.tau_out is not in the result of case " \
           "ret_p20_nominal; that line is left out" in html
    assert "(1 lines;" in html  # the retraction plot kept its pcu.w line
    assert "(3 lines;" in html  # drive_torque includes the failed case's partial result


def test_missing_result_file_is_a_warning(campaign_dir: Path):
    (campaign_dir / "cases" / "ext_p20_max" / "result.csv").unlink()
    html = write_report(campaign_dir).read_text()
    assert "case ext_p20_max: missing result file (cases/ext_p20_max/result.csv)" in html
    assert "(2 lines;" in html


def test_case_not_yet_in_the_manifest_is_pending(incomplete_campaign_dir: Path):
    _edit_json(incomplete_campaign_dir / "manifest.json",
               lambda d: d["cases"].pop("ret_m55_nominal"))
    html = write_report(incomplete_campaign_dir).read_text()
    assert 'data-case="ret_m55_nominal" data-status="pending"' in html


def test_incomplete_campaign_is_flagged_at_the_top(incomplete_campaign_dir: Path):
    html = write_report(incomplete_campaign_dir).read_text()
    flag = html.index('id="incomplete"')
    assert flag < html.index('id="cases"')
    assert "INCOMPLETE CAMPAIGN: 1 of 5 cases have no results yet" in html
    assert "<title>Campaign lrx350_tp01: INCOMPLETE</title>" in html
    summary = (incomplete_campaign_dir / "report" / "summary.csv").read_text()
    assert summary.endswith("ret_m55_nominal,pending,-55,nominal,,,,\n")


def test_custom_out_dir_links_back_to_the_cases(campaign_dir: Path, tmp_path: Path):
    html = write_report(campaign_dir, tmp_path / "elsewhere" / "rep").read_text()
    assert 'href="../../camp/cases/ext_p20_max/log.txt"' in html


def test_bad_label_template_falls_back_to_the_case_name(campaign_dir: Path):
    spec = json.loads((campaign_dir / "campaign.json").read_text())
    spec["report"]["plots"][0]["label"] = "{altitude} ft"
    (campaign_dir / "campaign.json").write_text(json.dumps(spec))
    html = write_report(campaign_dir).read_text()
    assert "label &#39;{altitude} ft&#39; cannot be formatted for case ext_m55_nominal" in html


# ---------------------------------------------------------------------------------------------
# Errors


def _edit_json(path: Path, edit) -> None:
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


def test_missing_manifest_is_a_report_error(campaign_dir: Path):
    (campaign_dir / "manifest.json").unlink()
    with pytest.raises(ReportError) as err:
        write_report(campaign_dir)
    assert str(err.value) == f"{campaign_dir / 'manifest.json'}: missing campaign manifest"


def test_missing_folder_is_a_report_error(tmp_path: Path):
    with pytest.raises(ReportError, match="not a campaign folder"):
        write_report(tmp_path / "nope")


@pytest.mark.parametrize("file, corrupt, message", [
    ("manifest.json", lambda p: p.write_text("{\"format\": "), "malformed campaign manifest: "),
    ("manifest.json", lambda p: _edit_json(p, lambda d: d.update(format="other/2")),
     "unsupported manifest format 'other/2'"),
    ("manifest.json", lambda p: _edit_json(p, lambda d: d.pop("complete")),
     "missing key 'complete'"),
    ("manifest.json", lambda p: _edit_json(p, lambda d: d["cases"].update(ghost={"status": "ok"})),
     "case 'ghost' is not defined in campaign.json"),
    ("campaign.json", lambda p: p.write_text("[]"),
     "malformed expanded campaign: expected a JSON object, got list"),
    ("campaign.json", lambda p: _edit_json(p, lambda d: d["report"]["plots"][0].update(name="a/b")),
     "report.plots[0].name 'a/b' must be a file name"),
    ("cases/ext_p20_max/summary.json", lambda p: p.unlink(), "missing case summary"),
    ("cases/ext_p20_nominal/summary.json",
     lambda p: _edit_json(p, lambda d: d["checks"][0].update(passed="yes")),
     "key 'checks[0].passed' must be bool, got str"),
    ("cases/ext_p20_nominal/summary.json",
     lambda p: _edit_json(p, lambda d: d["figures"].update(bad="x")),
     "figures['bad'] must be a number or null"),
])
def test_malformed_files_are_report_errors(campaign_dir: Path, file: str, corrupt, message: str):
    path = campaign_dir / file
    corrupt(path)
    with pytest.raises(ReportError) as err:
        write_report(campaign_dir)
    assert str(err.value).startswith(f"{path}: ")
    assert message in str(err.value)


# ---------------------------------------------------------------------------------------------
# Result CSV reader


def test_read_result_csv_quoted_names_events_and_truncated_row(tmp_path: Path):
    path = tmp_path / "r.csv"
    path.write_text('"time","a.b","der(x)",\n0,1,2,\n1,2,3,\n1,5,6,\n2,7,8,\n3,9\n')
    names, data = read_result_csv(path)
    assert names == ["time", "a.b", "der(x)"]
    np.testing.assert_array_equal(data, [[0, 1, 2], [1, 2, 3], [1, 5, 6], [2, 7, 8]])


def test_read_result_csv_header_only(tmp_path: Path):
    path = tmp_path / "r.csv"
    path.write_text("time,x\n")
    names, data = read_result_csv(path)
    assert names == ["time", "x"] and data.shape == (0, 2)


@pytest.mark.parametrize("text, message", [
    ("", "empty result CSV"),
    ("x,time\n0,1\n", "first column must be 'time', got 'x'"),
    ("time,x,x\n0,1,2\n", "duplicate column names: x"),
    ("time,x\n0,1\n1,oops\n2,3\n", "line 3: expected 2 numbers"),
])
def test_read_result_csv_errors(tmp_path: Path, text: str, message: str):
    path = tmp_path / "r.csv"
    path.write_text(text)
    with pytest.raises(ReportError, match=re.escape(message)):
        read_result_csv(path)


# ---------------------------------------------------------------------------------------------
# In a real browser


def _chromium() -> str:
    exe = shutil.which("chromium")
    if exe is None:
        pytest.skip("chromium is not installed (scripts/bootstrap.sh installs Debian's "
                    "'chromium' package); the report page was not checked in a browser")
    return exe


def test_report_renders_in_headless_chromium(report: Path, tmp_path: Path):
    """The table rows exist in the browser's DOM and every embedded PNG decoded (the page's
    own load script records ``naturalWidth`` for each image)."""
    proc = subprocess.run(
        [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", "--dump-dom",
         report.as_uri()],
        capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = _dom(proc.stdout)
    assert [r["data-case"] for r in dom.rows] == [c["name"] for c in CASES]
    assert len(dom.images) == len(PLOTS)
    assert [i.get("data-loaded") for i in dom.images] == ["yes"] * len(PLOTS)
    assert [i.get("data-natural-width") for i in dom.images] == ["800"] * len(PLOTS)
    assert dom.status.get("data-decoded") == str(len(PLOTS))
    assert "<script>alert(" not in proc.stdout
