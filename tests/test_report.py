"""The mission report (issue 17, item 4): `rascal run` writes runs/<name>/report.html, one
page from summary.json and the PNGs, that opens with no network."""

from __future__ import annotations

import base64
import json
from html.parser import HTMLParser

from conftest import rascal


class Page(HTMLParser):
    """What a browser would fetch (src, href), the headings and the table rows."""

    def __init__(self):
        super().__init__()
        self.fetches, self.headings, self.rows, self._in = [], [], 0, None

    def handle_starttag(self, tag, attrs):
        self.fetches += [v for k, v in attrs if k in ("src", "href") and v]
        self.rows += tag == "tr"
        self._in = tag if tag in ("h1", "h2") else None

    def handle_data(self, data):
        if self._in:
            self.headings.append(data.strip())
            self._in = None


def test_a_run_writes_its_report_that_opens_offline(tmp_path):
    out = tmp_path / "run"
    r = rascal("run", "--duration", "90", "--seed", "2", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    assert "report.html" in r.stdout
    summary = json.loads((out / "summary.json").read_text())
    text = (out / "report.html").read_text()
    page = Page()
    page.feed(text)
    sections = {"Map", "States", "Localization", "Rocks", "Timings"}
    assert sections <= set(page.headings), page.headings
    assert any(h.startswith("Goals") for h in page.headings)
    # Every picture inline, each a PNG; nothing fetched from anywhere.
    assert len(page.fetches) == 3, page.fetches
    for src in page.fetches:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "localization.png").is_file()
    # The figures a crew reads are the run's own.
    assert f"{summary['rocks_seen']} target rocks seen" in text
    assert f"{summary['rocks_collected']} collected" in text
    assert len(summary["goals"]) >= 2 and text.count("<td>classifier</td>") == sum(
        g["source"] == "classifier" for g in summary["goals"]
    )
    reached, reachable = summary["audit"]["goals_reached"], summary["audit"]["goals_reachable"]
    assert f"<b>{reached}/{reachable}</b>" in text
    # Built again from the folder alone: the same page.
    (out / "report.html").unlink()
    r = rascal("report", out)
    assert r.returncode == 0, r.stderr
    assert (out / "report.html").read_text() == text


def test_a_folder_that_is_not_a_run_gets_a_clear_error(tmp_path):
    r = rascal("report", tmp_path)
    assert r.returncode != 0 and "summary.json" in r.stderr
    (tmp_path / "summary.json").write_text("{not json")
    r = rascal("report", tmp_path)
    assert r.returncode != 0 and "summary.json" in r.stderr and "not JSON" in r.stderr
    (tmp_path / "summary.json").write_text('{"scenario": "rockyard"}')
    r = rascal("report", tmp_path)
    assert r.returncode != 0 and "not a mission summary" in r.stderr
    r = rascal("report", tmp_path / "absent")
    assert r.returncode != 0 and "not a folder" in r.stderr
