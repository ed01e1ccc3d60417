"""The bench's report.html: one self-contained page whose verdict table a browser shows.

It is rendered in headless Chromium (Debian's ``chromium``): the DOM after its script, the console
(any message fails: the page logs nothing, unless its own layout check finds it wider than the
window), and screenshots at 1280 and 400 px kept with the test's output (and copied into
``$FORMATION_MJ_ARTIFACTS`` where CI sets it). Without Chromium the browser test is skipped, but
not where ``FORMATION_MJ_REQUIRE_BROWSER`` is set (CI sets it).
"""

import json
import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from formation_mj import page, spec
from formation_mj.cli import main

BROWSER = (
    shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
)


class Tables(HTMLParser):
    """The verdict table's rows (their cells' classes and plants), the page's links, images and
    external references."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[dict]] = []
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.images: list[str] = []
        self.outside: list[str] = []
        self._in_verdicts = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "table" and a.get("id") == "verdicts":
            self._in_verdicts = True
        elif tag == "table":
            self._in_verdicts = False
        if self._in_verdicts and tag == "tr" and a.get("class") == "promise":
            self.rows.append([])
        if self._in_verdicts and tag == "td" and self.rows:
            self.rows[-1].append(a)
        if tag == "a" and "href" in a:
            self.links.append(a["href"])
        if tag == "img":
            self.images.append(a["src"])
        for key in ("src", "href"):
            if a.get(key, "").startswith(("http:", "https:", "//")):
                self.outside.append(a[key])

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_verdicts = False


def parse(text: str) -> Tables:
    t = Tables()
    t.feed(text)
    return t


@pytest.fixture(scope="module")
def bench(tmp_path_factory) -> Path:
    """A short bench of seed 002's three scenarios (tagged virtual-leader) on both plants, figures
    and fragility marks in."""
    out = tmp_path_factory.mktemp("html") / "bench"
    argv = [
        "bench",
        "--suite",
        "virtual-leader",
        "--duration",
        "0.4",
        "--workers",
        "1",
        "--out",
        str(out),
    ]
    assert main(argv) in (0, 1)
    return out


def test_the_page_holds_a_verdict_row_per_promise_with_both_plants_and_links_that_resolve(bench):
    html = (bench / "report.html").read_text()
    t = parse(html)
    md = (bench / "report.md").read_text().split("## Promises by plant")[1].split("\n## ")[0]
    promises = [x for x in md.splitlines() if x.startswith("| ") and "](#" in x]
    assert promises and len(t.rows) == len(promises)
    for row in t.rows:
        assert [c.get("data-plant") for c in row[3:]] == ["ideal", "mujoco"]
        assert all(c["class"] in ("pass", "fail", "na") for c in row[3:])
    report = json.loads((bench / "report.json").read_text())
    for g in report["scenarios"]:  # every scenario has its section
        assert any(i.startswith(g["scenario"] + "-") for i in t.ids), g["scenario"]
    for href in (h for h in t.links if h.startswith("#")):
        assert href[1:] in t.ids, href  # every link to a section finds it
    assert t.images and all((bench / src).is_file() for src in t.images)  # figures beside it
    assert not t.outside  # nothing fetched
    assert "<style>" in html and "<script>" in html and "<details" in html


def test_markdown_subset_renders_tables_code_and_links():
    html = page.markdown(["## A *b*", "", "text with `code` and [a link](#x) and **bold**", "",
                          "| h1 | h2 |", "|---|---|", "| 1 | <b> |", "", "```", "a < b", "```",
                          "- one", "- two"])  # fmt: skip
    assert '<h3 id="a-b">A <em>b</em></h3>' in html
    assert "<code>code</code>" in html and '<a href="#x">a link</a>' in html
    assert '<table class="sortable">' in html and "<td>&lt;b&gt;</td>" in html
    assert "<pre>a &lt; b</pre>" in html and "<li>two</li>" in html


def _chromium(url: str, width: int, shot: Path, budget_ms: int = 2000) -> tuple[str, list[str]]:
    """The DOM after the page's script at a window ``width`` px wide, and every console line;
    a screenshot into ``shot``."""
    flags = [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             f"--window-size={width},900", "--enable-logging=stderr", "--log-level=0",
             f"--virtual-time-budget={budget_ms}"]  # fmt: skip
    dom = subprocess.run([*flags, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    subprocess.run([*flags, f"--screenshot={shot}", url], capture_output=True, timeout=120)
    console = [x for x in dom.stderr.splitlines() if ":CONSOLE" in x]
    return dom.stdout, console


# Chromium is a system package (apt), which the README's pip command cannot install: on a machine
# without it this one test skips, saying so; CI installs it and sets FORMATION_MJ_REQUIRE_BROWSER,
# under which a missing browser fails instead.
@pytest.mark.skipif(
    BROWSER is None and not os.environ.get("FORMATION_MJ_REQUIRE_BROWSER"),
    reason="no chromium here (CI installs it and requires this test)",
)
def test_chromium_shows_the_verdict_table_without_a_console_error_at_1280_and_400_px(
    bench, tmp_path
):
    assert BROWSER is not None, "FORMATION_MJ_REQUIRE_BROWSER is set but chromium is missing"
    url = (bench / "report.html").resolve().as_uri()
    expected = len(parse((bench / "report.html").read_text()).rows)
    kept = os.environ.get("FORMATION_MJ_ARTIFACTS")
    for width in (1280, 400):
        shot = tmp_path / f"report-{width}px.png"
        dom, console = _chromium(url, width, shot)
        assert not console, console
        t = parse(dom)
        assert len(t.rows) == expected and all(len(r) == 5 for r in t.rows)
        assert shot.is_file() and shot.stat().st_size > 10_000
        if kept:
            Path(kept).mkdir(parents=True, exist_ok=True)
            shutil.copy(shot, Path(kept) / shot.name)
        print(f"screenshot: {shot}")
    # and the console check is real: a page that throws, or overflows 400 px, is caught
    broken = tmp_path / "broken.html"
    broken.write_text((bench / "report.html").read_text().replace(
        "</body>", '<div style="width:2000px">wide</div><script>nothing();</script></body>'))  # fmt: skip
    _, console = _chromium(broken.as_uri(), 400, tmp_path / "broken.png")
    assert any("nothing is not defined" in x for x in console)
    assert any("wider than the window" in x for x in console)


def test_the_smoke_suite_has_every_paper_on_both_plants_and_the_shared_tasks():
    """What CI's smoke bench runs (``bench --suite smoke``): every registered built-in paper, each
    on both plants, and tasks on which laws from several papers meet."""
    from formation_mj import catalog
    from formation_mj.registry import PAPERS

    smoke = [e for e in catalog.entries() if "smoke" in e.tags]
    kinds = {spec.load(e.name).law.kind for e in smoke}
    assert kinds == {k for k in PAPERS if k not in PAPERS.external}
    assert all(set(e.plants) == {"ideal", "mujoco"} for e in smoke)
    assert len([e for e in smoke if "task" in e.tags]) >= 2
