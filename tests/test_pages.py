"""The pages of a run and of a sweep: what they reference exists, what they show is escaped, and
in a real headless Chromium every image and the video load, the table sorts and every link
resolves."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest

import mirrorsim
from mirrorsim import pages, plugins, report
from tests.conftest import load_readme_plugin

SEEDS = (2, 9, 10)  # as text, 10 < 2 < 9: a numeric sort is told from a text sort


class _Tags(HTMLParser):
    """Every start tag of a page with its attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str]]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, {k: v or "" for k, v in attrs}))


def tags(page: Path) -> list[tuple[str, dict[str, str]]]:
    parser = _Tags()
    parser.feed(page.read_text())
    return parser.tags


def references(page: Path) -> list[str]:
    return [a[k] for _, a in tags(page) for k in ("src", "href") if k in a]


def write_video(path: Path, frames: int = 20) -> Path:
    """A small real H.264 mp4 (a square moving across), as the renderer writes one."""
    import imageio_ffmpeg

    w, h = 64, 48
    writer = imageio_ffmpeg.write_frames(
        str(path), (w, h), fps=10, codec="libx264", pix_fmt_out="yuv420p", ffmpeg_log_level="error"
    )
    writer.send(None)
    for k in range(frames):
        frame = np.zeros((h, w, 3), np.uint8)
        frame[10:30, 2 * k : 2 * k + 16] = (255, 128, 0)
        writer.send(frame.tobytes())
    writer.close()
    return path


def _has_mp4_writer() -> bool:
    return importlib.util.find_spec("imageio_ffmpeg") is not None


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A real sweep of the README's circle world, three runs in folders named the way Hydra names
    them, one with a recall video, and the report's pages."""
    root = tmp_path_factory.mktemp("site")
    module = load_readme_plugin(root, "circle_pages_plugin")
    try:
        sweep = root / "sweep"
        for seed in SEEDS:
            mirrorsim.run(
                [
                    "+world=circle",
                    "attention.novelty=0.9",
                    f"seed={seed}",
                    f"datasets_dir={root / 'datasets'}",
                ],
                run_dir=sweep / f"+world=circle,seed={seed}",
            )
        video = None
        if _has_mp4_writer():  # as rendering would: before the report writes the pages again
            video = write_video(sweep / f"+world=circle,seed={SEEDS[0]}" / "recall.mp4")
        report.make_report(sweep, quiet=True)
        yield sweep, video
    finally:
        plugins.unregister(module)
        sys.modules.pop("circle_pages_plugin", None)


def _pages(sweep: Path) -> list[Path]:
    return [sweep / pages.PAGE, *sorted(sweep.glob("*/" + pages.PAGE))]


def test_every_file_a_page_references_exists_and_none_is_fetched(site):
    sweep, video = site
    found = _pages(sweep)
    assert len(found) == 1 + len(SEEDS)
    for page in found:
        refs = references(page)
        assert refs, page
        for ref in refs:
            assert not urlparse(ref).scheme and not ref.startswith("//"), ref  # relative only
            assert (page.parent / unquote(ref)).exists(), (page, ref)
    sweep_refs = references(sweep / pages.PAGE)
    for seed in SEEDS:  # each run linked to its own page
        assert f"%2Bworld%3Dcircle%2Cseed%3D{seed}/index.html" in sweep_refs
    assert "distance.png" in sweep_refs and "summary.csv" in sweep_refs
    run = sweep / f"+world=circle,seed={SEEDS[0]}"
    run_tags = tags(run / pages.PAGE)
    assert {a["src"] for t, a in run_tags if t == "img"} == {"activation.png", "network.png"}
    if video is not None:
        assert [a["src"] for t, a in run_tags if t == "video"] == ["recall.mp4"]


def test_the_run_page_shows_the_metrics_the_run_wrote(site):
    sweep, _ = site
    run = sweep / f"+world=circle,seed={SEEDS[1]}"
    metrics = json.loads((run / "metrics.json").read_text())
    text = (run / pages.PAGE).read_text()
    # the matrix: the learned distance, then each control's, in the controls' order
    columns, rows, _ = pages.measure_table(metrics)
    assert columns == ["learned", "shuffled", "nearest", "snapshot", "centre"]
    distance = next(r for r in rows if r[0] == "distance")
    assert distance[1:] == [metrics["distance"], *(metrics[f"distance_{c}"] for c in columns[1:])]
    for value in distance[1:]:
        assert f'data-v="{value!r}"' in text
    assert f'data-v="{metrics["duration_s"]!r}"' in text  # the complete metrics, timings too
    assert "mirrorsim +world=circle attention.novelty=0.9 seed=9" in text  # the command again
    assert "novelty: 0.9" in text  # the composed config


def test_pages_escape_whatever_they_show(tmp_path):
    run = tmp_path / 'odd <name> & "quotes"'
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text("world:\n  name: <img src=x onerror=alert(1)>\n")
    (run / "fig <1>.png").write_bytes(b"not really a png")
    metrics = {
        "world": "<b>w</b>",
        "seed": 1,
        "note": "</td><script>alert(1)</script>",
        "energy": 1.0,
        "energy_shuffled": 2.0,
        "controls": ["shuffled"],
    }
    page = pages.run_page(run, metrics)
    found = tags(page)
    assert {t for t, _ in found} <= {
        "html", "head", "meta", "title", "style", "body", "h1", "h2", "p", "a", "table", "thead",
        "tbody", "tr", "th", "td", "figure", "img", "figcaption", "pre", "details", "summary",
        "ul", "li",
    }  # fmt: skip
    text = page.read_text()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "&lt;img src=x onerror=alert(1)&gt;" in text
    assert "odd &lt;name&gt; &amp; &quot;quotes&quot;" in text
    (img,) = [a for t, a in found if t == "img"]
    assert img["src"] == "fig%20%3C1%3E.png" and (run / unquote(img["src"])).is_file()

    rows = [{"run_dir": run.name, "seed": 1, "world": "<i>"}]
    sweep = pages.sweep_page(tmp_path, rows, ["world", "seed"], [], note="1 <of> 1")
    text = sweep.read_text()
    assert "&lt;i&gt;" in text and "1 &lt;of&gt; 1" in text and "<i>" not in text
    links = [a["href"] for t, a in tags(sweep) if t == "a"]
    assert links == ["odd%20%3Cname%3E%20%26%20%22quotes%22/index.html"]
    assert (tmp_path / unquote(links[0])).is_file()


def test_sort_values_are_exact_numbers_or_text():
    assert pages.sort_value(0.1) == "0.1" and pages.sort_value(10) == "10"
    assert pages.sort_value(float("nan")) == "" and pages.sort_value(None) == ""
    assert pages.sort_value(float("inf")) == "Infinity"
    assert pages.sort_value(True) == "true"
    assert pages.shown(0.123456) == "0.1235" and pages.shown(["a", 1]) == "a, 1"


# -- in a real browser -------------------------------------------------------------------------

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """Headless Chromium driven by selenium; skips when either is missing."""
    chromium = next(
        (
            shutil.which(n)
            for n in ("chromium", "chromium-browser", "google-chrome")
            if shutil.which(n)
        ),
        None,
    )
    driver = shutil.which("chromedriver")
    if chromium is None or driver is None:
        pytest.skip(
            "no Chromium and chromedriver found: install the Debian packages chromium and "
            "chromium-driver (.ci/run does)"
        )
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    # the driver named, so selenium never looks for one on the network
    chrome = webdriver.Chrome(options=options, service=webdriver.ChromeService(driver))
    chrome.set_page_load_timeout(30)
    yield chrome
    chrome.quit()


def _open(browser, page: Path) -> None:
    browser.get(page.resolve().as_uri())
    browser.execute_async_script(  # every image settled: loaded or failed
        "var done = arguments[arguments.length - 1];"
        "var images = Array.from(document.images);"
        "Promise.all(images.map(function (i) { return i.complete ? 0 : new Promise("
        "function (r) { i.onload = i.onerror = r; }); })).then(function () { done(); });"
    )


def _column(browser, name: str) -> list[str]:
    return browser.execute_script(
        "var name = arguments[0];"
        "var heads = Array.from(document.querySelectorAll('table.sortable thead th'));"
        "var col = heads.findIndex(function (h) { return h.textContent === name; });"
        "return Array.from(document.querySelectorAll('table.sortable tbody tr')).map("
        "function (r) { return r.cells[col].getAttribute('data-v'); });",
        name,
    )


def _click_header(browser, name: str) -> None:
    from selenium.webdriver.common.by import By

    (head,) = [
        h for h in browser.find_elements(By.CSS_SELECTOR, "table.sortable th") if h.text == name
    ]
    head.click()


def test_in_chromium_the_images_load_the_links_resolve_and_nothing_is_fetched(site, browser):
    sweep, _ = site
    for page in _pages(sweep):
        _open(browser, page)
        images = browser.execute_script(
            "return Array.from(document.images).map(function (i) {"
            " return [i.getAttribute('src'), i.naturalWidth]; });"
        )
        assert images, page
        for src, width in images:
            assert width > 0, f"{page}: image {src} did not load"
        for url in browser.execute_script(
            "return Array.from(document.links).map(function (a) { return a.href; });"
        ):
            parsed = urlparse(url)
            assert parsed.scheme == "file", url
            assert Path(unquote(parsed.path)).exists(), f"{page}: link {url} resolves to nothing"
        fetched = browser.execute_script(
            "return performance.getEntriesByType('resource').map(function (e) { return e.name; });"
        )
        assert all(u.startswith("file://") for u in fetched), fetched
    # and a run's link in the table opens that run's page
    from selenium.webdriver.common.by import By

    _open(browser, sweep / pages.PAGE)
    browser.find_element(By.CSS_SELECTOR, "table.sortable tbody a").click()
    assert browser.title.startswith("mirrorsim run: circle")


def test_in_chromium_the_summary_sorts_by_any_column(site, browser):
    sweep, _ = site
    _open(browser, sweep / pages.PAGE)
    _click_header(browser, "seed")
    assert _column(browser, "seed") == ["2", "9", "10"]  # numbers, not text ("10" < "2")
    _click_header(browser, "seed")
    assert _column(browser, "seed") == ["10", "9", "2"]
    _click_header(browser, "distance")
    values = [float(v) for v in _column(browser, "distance")]
    assert values == sorted(values)
    _click_header(browser, "run")
    names = _column(browser, "run")
    assert names == sorted(names)  # text columns sort as text


def test_in_chromium_the_recall_video_plays(site, browser):
    sweep, video = site
    if video is None:
        pytest.skip("no mp4 writer installed (imageio-ffmpeg): no video to play")
    _open(browser, video.parent / pages.PAGE)
    state = browser.execute_async_script(
        "var done = arguments[arguments.length - 1];"
        "var v = document.querySelector('video');"
        "function report() { done([v.readyState, v.error && v.error.code, v.videoWidth]); }"
        "v.preload = 'auto';"
        "if (v.readyState >= 2 || v.error) { report(); } else {"
        " v.addEventListener('loadeddata', report); v.addEventListener('error', report);"
        " v.load(); }"
    )
    ready, error, width = state
    assert error is None, f"the video failed to load (MediaError code {error})"
    assert ready >= 2 and width == 64  # a frame decoded: H.264 plays in place
