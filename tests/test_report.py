"""tfgyro demo and the report: numbers from the files, every figure rendered, safe folders."""

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

from tfgyro.cli import main


class Tables(HTMLParser):
    """Collects the tables of a page by id, as lists of rows of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables, self.current, self.row, self.cell = {}, None, None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.current = self.tables.setdefault(attrs.get("id", f"t{len(self.tables)}"), [])
        elif tag == "tr" and self.current is not None:
            self.row = []
        elif tag in ("td", "th") and self.row is not None:
            self.cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.cell is not None:
            self.row.append(self.cell.strip())
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.current.append(self.row)
            self.row = None
        elif tag == "table":
            self.current = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    folder = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--quick", "--out", str(folder), "--force"]) == 0
    return folder


def test_report_numbers_are_the_calibration_files(demo):
    page = (demo / "report.html").read_text()
    parser = Tables()
    parser.feed(page)
    summary = parser.tables["summary"]
    header, rows = summary[0], {r[0]: r for r in summary[1:]}
    assert header[:5] == ["coefficient", "predicted from physics", "identified", "± σ", "truth"]
    cal = json.loads((demo / "calibration.json").read_text())["coefficients"]
    truth = json.loads((demo / "logs" / "truth.json").read_text())["coefficients"]
    for name, entry in cal.items():
        assert float(rows[name][2]) == pytest.approx(entry["value"], rel=1e-5), name
        assert float(rows[name][3]) == pytest.approx(entry["sigma"], rel=1e-2), name
        assert rows[name][-1] == entry["unit"]
        if name in truth:
            assert float(rows[name][4]) == pytest.approx(truth[name]["value"], rel=1e-5)
    assert len(re.findall(r'<img [^>]*src="data:image/png;base64,[A-Za-z0-9+/=]{1000,}"', page)) == 6
    assert "http://" not in page and "https://" not in page  # self-contained: nothing fetched
    assert "noise" in parser.tables


def test_report_renders_in_headless_chromium(demo, tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    assert browser, "Debian's chromium is needed; `make test` installs it when absent"
    dom = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                          f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000", "--dump-dom",
                          (demo / "report.html").as_uri()], capture_output=True, text=True, timeout=120).stdout
    sizes = re.search(r'data-figures="([^"]*)"', dom)
    assert sizes, "the page did not finish loading"
    figures = [tuple(map(int, s.split("x"))) for s in sizes.group(1).split(",")]
    assert len(figures) == 6 and all(w > 100 and h > 100 for w, h in figures)
    assert 'id="summary"' in dom


def test_demo_refuses_a_folder_that_is_not_empty(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["demo", "--quick", "--out", str(tmp_path)]) == 2
    assert "is not empty" in capsys.readouterr().err and (tmp_path / "keep.txt").exists()


def test_interrupted_demo_leaves_no_report(tmp_path, monkeypatch, capsys):
    import tfgyro.workflows.demo as demo_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(demo_module, "build_report", interrupted)
    assert main(["demo", "--quick", "--out", str(tmp_path / "d")]) == 130
    assert not (tmp_path / "d" / "report.html").exists()
    assert not list((tmp_path / "d").glob(".report.html*"))


def test_report_from_a_users_calibration_without_truth(demo, tmp_path):
    logs = demo / "logs"
    code = main(["report", "--cal", str(demo / "calibration.json"), "--logs", str(logs / "tumble.parquet"),
                 "--logs", str(logs / "rate_table_+25C.parquet"), "--static", str(logs / "static.parquet"),
                 "--out", str(tmp_path / "r")])
    assert code == 0
    parser = Tables()
    parser.feed((tmp_path / "r" / "report.html").read_text())
    header = parser.tables["summary"][0]
    assert "truth" not in header and header[1] == "predicted from physics"
