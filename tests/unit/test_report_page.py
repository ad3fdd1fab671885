"""`crushsim report` as a page to share, on the session's tiny twins (conftest.py): one id per
heading, unique; no Markdown left in the HTML; the scenario file copied beside the report and
linked relatively; no path of this machine anywhere; the studies not run in one line; a yield
that does not apply (the unbreakable oedometer) read as none; and, in a headless Chromium, every
image of report.html loads.

The browser test needs Chromium (`make browser`: `apt-get install -y chromium` on Debian);
without it it is skipped, saying so. The other tests need no browser.
"""

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from PIL import Image

from crushsim.analysis.document import titles, write_report

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


@pytest.fixture(scope="module")
def report(tiny, tmp_path_factory) -> Path:
    """The results folder of a report written from copies of the tiny twins and their sample
    (the fixture's files are left as they are), the scenario file in a folder of its own."""
    root = tmp_path_factory.mktemp("page")
    folder, scenarios = root / "results", root / "elsewhere" / "scenarios"
    folder.mkdir()
    scenarios.mkdir(parents=True)
    for path in (tiny.crushable, tiny.unbreakable, tiny.sample):
        shutil.copy(path, folder / path.name)
    shutil.copy(tiny.scenario, scenarios / "oedometer.toml")  # the tiny runs' [run] name
    write_report(folder, scenarios)
    return folder


def page(folder: Path) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def test_every_id_is_unique(report):
    ids = re.findall(r"\sid='([^']*)'", page(report))
    assert len(ids) >= 4 and len(ids) == len(set(ids)), ids
    # the study and its scenario share a name; their ids do not
    assert {"study-oedometer", "scenario-oedometer", "source-oedometer"} <= set(ids)


def test_no_markdown_is_left_in_the_html(report):
    html = page(report)
    text = re.sub(r"<[^>]+>", "", html)  # what a reader sees
    assert "`" not in html and "**" not in text and "](" not in text and "![" not in text
    assert "<code>make all</code>" in html  # the Markdown's code spans drawn as code
    md = (report / "report.md").read_text()
    assert "`make all`" in md


ABSOLUTE = re.compile(r"(?:^|[\s'\"(=:,])(/(?:[\w.@-]+/)+[\w.@-]*)")


def test_no_path_of_this_machine_is_in_the_report(report):
    for name in ("report.html", "report.md"):
        text = (report / name).read_text(encoding="utf-8")
        for needle in (str(report), str(report.resolve()), str(report.parent), "file:"):
            assert needle not in text, (name, needle)
        assert not ABSOLUTE.findall(text), (name, ABSOLUTE.findall(text)[:5])


def test_the_scenario_file_is_copied_beside_the_report_and_linked_relatively(report, tiny):
    html = page(report)
    links = re.findall(r"<a href='([^']*)'>scenario file</a>", html)
    assert links == ["scenarios/oedometer.toml"]
    assert (report / links[0]).read_text() == tiny.scenario.read_text()  # the one it ran
    for src in re.findall(r"(?:src|href)='([^']*)'", html):
        assert not Path(src).is_absolute() and ".." not in Path(src).parts, src
        assert (report / src).is_file(), src


def test_the_studies_not_run_are_one_line(report):
    md = (report / "report.md").read_text()
    others = [t for p, t in titles().items() if p != "oedometer"]
    lines = [line for line in md.splitlines() if line.startswith("Not run in this folder: ")]
    assert len(lines) == 1 and all(t in lines[0] for t in others)
    assert all(f"## {t}" not in md for t in others) and "## Oedometer" in md
    assert md.count("### Against the source study") == 1


def test_a_yield_that_does_not_apply_is_none(report):
    unbreakable = json.loads(
        (report / "analysis" / "tiny_unbreakable" / "summary.json").read_text())
    crushable = json.loads((report / "analysis" / "tiny" / "summary.json").read_text())
    assert unbreakable["study"]["yield"]["stress"] is None
    assert "no disk broke" in unbreakable["study"]["yield"]["none"]
    assert crushable["study"]["yield"]["stress"] > 0 and "none" not in crushable["study"]["yield"]
    md = (report / "report.md").read_text()
    row = re.search(r"^\| yield stress \[kPa\] \| (\S+) \| (\S+) \|$", md, re.M)
    assert float(row.group(1)) == pytest.approx(crushable["study"]["yield"]["stress"] / 1e3,
                                                rel=1e-3)
    assert row.group(2) == "none"
    assert "Yield stress, unbreakable: none, no disk broke in the loading" in md


# --- in a headless browser ---------------------------------------------------------------------

def browser() -> str:
    found = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
    if found is None:
        pytest.skip("no Chromium on this machine (looked for " + ", ".join(BROWSERS) + "): "
                    "`make browser` installs Debian's (apt-get install -y chromium)")
    return found


CHECK = ("<script>addEventListener('load', () => {const images = [...document.images];"
         "document.body.dataset.images = images.length; document.body.dataset.broken = "
         "JSON.stringify(images.filter(i => !(i.complete && i.naturalWidth > 0))"
         ".map(i => i.getAttribute('src')));});</script>")
HEADLESS = ("--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--allow-file-access-from-files")


def test_every_image_of_the_page_loads_in_a_headless_browser(report):
    exe = browser()
    html = page(report)
    n_images = html.count("<img ")
    assert n_images >= 4
    check = report / ".report_check.html"  # beside report.html: the same relative paths
    check.write_text(html.replace("</body>", CHECK + "</body>"), encoding="utf-8")
    try:
        done = subprocess.run([exe, *HEADLESS, "--virtual-time-budget=20000", "--dump-dom",
                               check.as_uri()], capture_output=True, text=True, timeout=120)
    finally:
        check.unlink()
    body = re.search(r"<body([^>]*)>", done.stdout)
    assert body, done.stderr[-2000:]
    attrs = dict(re.findall(r'data-(\w+)="([^"]*)"', body.group(1)))
    assert int(attrs["images"]) == n_images
    assert json.loads(attrs["broken"].replace("&quot;", '"')) == []
    # and the page as a reader sees it: a screenshot, drawn
    shot = report / "screenshot.png"
    subprocess.run([exe, *HEADLESS, "--window-size=1280,2400", f"--screenshot={shot}",
                    (report / "report.html").as_uri()], capture_output=True, timeout=120)
    with Image.open(shot) as image:
        assert image.size == (1280, 2400)
        colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
    assert colours is None or len(colours) > 100  # text, tables and figures drawn, not blank
