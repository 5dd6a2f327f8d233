"""The pages of a run and of a sweep: what they reference exists, what they show is escaped, each
measure has its unit and definition, the sweep's table has a compact view, the video's controls
leave its caption uncovered, and in a real headless Chromium every image and the video load, the
tables sort and every link resolves."""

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
from mirrorsim import plugins
from mirrorsim.outputs import pages, report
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


class _Tables(HTMLParser):
    """Every table of a page: its class, whether it lies inside a ``<details>``, its header's
    cells (``heads``: attributes, ``head``: texts) and its body's rows (``rows``: the cells'
    texts, ``titles``: each cell's ``<abbr>`` tooltip, empty where it has none)."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[dict] = []
        self._details = self._thead = 0
        self._cell: list[str] | None = None
        self._row: list[str] = []
        self._titles: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if tag == "details":
            self._details += 1
        elif tag == "thead":
            self._thead = 1
        elif tag == "table":
            self.tables.append(
                {"class": a.get("class", "").split(), "folded": self._details > 0, "heads": [],
                 "head": [], "head_titles": [], "rows": [], "titles": []}
            )  # fmt: skip
        elif tag == "tr":
            self._row, self._titles = [], []
        elif tag in ("td", "th"):
            self._cell = []
            self._titles.append("")
            if tag == "th":
                self.tables[-1]["heads"].append(a)
        elif tag == "abbr" and self._cell is not None:
            self._titles[-1] = a.get("title", "")

    def handle_endtag(self, tag):
        if tag == "details":
            self._details -= 1
        elif tag == "thead":
            self._thead = 0
        elif tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr":
            table = self.tables[-1]
            if self._thead:
                table["head"], table["head_titles"] = self._row, self._titles
            else:
                table["rows"].append(self._row)
                table["titles"].append(self._titles)

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def tables(page: Path) -> list[dict]:
    parser = _Tables()
    parser.feed(page.read_text())
    return parser.tables


def table(page: Path, cls: str) -> dict:
    (found,) = [t for t in tables(page) if cls in t["class"]]
    return found


def rows_by_key(found: dict) -> dict[str, dict[str, str]]:
    """A table's body rows by their first cell, each a mapping header text -> cell text."""
    return {r[0]: dict(zip(found["head"], r, strict=True)) for r in found["rows"]}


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
        "ul", "li", "abbr",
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


# -- units and definitions, the compact table, the video's band --------------------------------

B21_METRICS = {
    "world": "b21",
    "seed": 0,
    "novelty": 0.3,
    "nodes": 10,
    "edges": 14,
    "energy": 75.0,
    "energy_handcrafted": 1016.0,
    "energy_shuffled": 143.0,
    "avoidance_triggers": 1.0,
    "avoidance_triggers_handcrafted": 0.0,
    "avoidance_triggers_shuffled": 1.0,
    "recall_no_node_fraction": 0.07,
    "duration_s": 18.2,
    "zz_hook_value": 3,  # a key a plug-in's hook added: shown, without a definition
    "baselines": ["handcrafted"],
    "controls": ["shuffled"],
}


def test_the_run_page_gives_each_measure_its_unit_and_definition(tmp_path):
    page = pages.run_page(tmp_path, B21_METRICS)
    measures = table(page, "measures")
    assert measures["head"] == ["measure", "unit", "learned", "handcrafted", "shuffled",
                                "what it is"]  # fmt: skip
    by_key = rows_by_key(measures)
    assert list(by_key) == ["energy", "avoidance_triggers"]  # the world's headline first
    energy = by_key["energy"]
    assert energy["unit"] == "units" and energy["learned"] == "75"
    assert "energy band" in energy["what it is"] and "avoidance_penalty" in energy["what it is"]
    tip = measures["titles"][0][0]  # the measure's name: its definition as a tooltip
    assert "energy band" in tip and "[units]" in tip
    assert by_key["avoidance_triggers"]["unit"] == "per episode"
    # what drives each column's recall, its header's tooltip
    drivers = dict(zip(measures["head"], measures["head_titles"], strict=True))
    assert "hand-crafted wall follower" in drivers["handcrafted"]
    assert "coupling permuted" in drivers["shuffled"]
    # the rest of the run: its counts, timings and identity, each with unit and definition
    values = rows_by_key(table(page, "values"))
    assert values["duration_s"]["unit"] == "s"
    assert (
        values["nodes"]["unit"] == "nodes" and "attention network" in values["nodes"]["what it is"]
    )
    assert "no node recognised" in values["recall_no_node_fraction"]["what it is"]
    assert values["recall_no_node_fraction"]["unit"] == "0-1"
    assert values["zz_hook_value"] == {"key": "zz_hook_value", "unit": "", "value": "3",
                                       "what it is": ""}  # fmt: skip


def test_describe_knows_the_worlds_measures_and_falls_back():
    unit, definition = pages.describe("wrist_distance", "humanoid")
    assert unit == "m" and "right wrist" in definition
    unit, definition = pages.describe("scaled_score", "humanoid")
    assert "goal points over the demonstrator's" in definition
    # a control's measure: the measure's unit, said to be the same with that control driving
    unit, definition = pages.describe("energy_wallleft", "b21")
    assert unit == "units" and "wallleft driving" in definition and "energy band" in definition
    unit, definition = pages.describe("mirror_index_lag_shuffled", "humanoid")
    assert unit == "0-1" and definition.startswith("mirror_index_lag with shuffled driving")
    # a world's measures are its own: another world's energy is not the B21's
    assert pages.describe("energy", "circle") == ("", "")
    assert pages.describe("no_such_key", "b21") == ("", "")
    assert pages.describe("hook_s") == ("s", "wall-clock time")
    # every entry of the table has a definition; each world's headline measures are in it
    for world, entries in pages.MEASURES.items():
        assert all(definition for _, definition in entries.values()), world
    for world in ("b21", "humanoid"):
        heads = pages.headline_measures(world)
        assert heads and all(pages.describe(m, world)[1] for m in heads), world


def test_the_world_s_own_declaration_defines_a_measure_the_table_lacks(site):
    sweep, _ = site
    run = sweep / f"+world=circle,seed={SEEDS[0]}"
    distance = rows_by_key(table(run / pages.PAGE, "measures"))["distance"]
    assert distance["what it is"] == "distance to the demonstrator"  # its sweep figure's label


def test_the_sweep_page_has_a_compact_table_and_every_column_under_it(site):
    sweep, _ = site
    page = sweep / pages.PAGE
    compact, full = table(page, "compact"), table(page, "full")
    keys = [h["data-key"] for h in compact["heads"]]
    assert keys == ["run", "novelty", "seed", "nodes", "distance", "distance_shuffled",
                    "distance_nearest", "distance_snapshot", "distance_centre"]  # fmt: skip
    full_keys = [h["data-key"] for h in full["heads"]]
    assert len(full_keys) > len(keys) and set(keys) <= set(full_keys)
    assert "duration_s" in full_keys and "duration_s" not in keys
    assert not compact["folded"] and full["folded"]  # all columns: under a <details>
    assert len(compact["rows"]) == len(full["rows"]) == len(SEEDS)
    # the headers' tooltips and units; the compact columns' definitions to read
    titles = dict(zip(keys, compact["head_titles"], strict=True))
    assert titles["distance"] == "distance to the demonstrator"
    assert "nodes after learning" in titles["nodes"]
    text = page.read_text()
    assert '<span class="unit">nodes</span>' in text
    assert "<dt>distance</dt><dd>distance to the demonstrator</dd>" in text
    assert "<dt>&hellip;_shuffled</dt>" in text
    assert "All columns (" in text and 'href="summary.csv"' in text


def test_compact_columns_are_the_identity_and_the_headline_measures_with_their_controls(tmp_path):
    rows = [{**B21_METRICS, "run_dir": "a"}, {**B21_METRICS, "seed": 1, "run_dir": "b"}]
    columns = sorted(k for k, v in B21_METRICS.items() if not isinstance(v, list))
    assert pages.compact_columns(rows, columns) == [
        "novelty", "seed", "nodes", "energy", "energy_handcrafted", "energy_shuffled",
    ]  # fmt: skip
    two = [*rows, {"world": "humanoid", "scaled_score": 1.0, "wrist_distance": 0.03}]
    assert pages.compact_columns(two, [*columns, "scaled_score", "wrist_distance"]) == [
        "world", "novelty", "seed", "nodes", "energy", "energy_handcrafted", "energy_shuffled",
        "scaled_score", "wrist_distance",
    ]  # fmt: skip
    # no headline measure known: no compact view, the page has the one table
    unknown = [{"world": "nowhere", "x": 1, "run_dir": "a"}]
    assert pages.compact_columns(unknown, ["world", "x"]) == []
    page = pages.sweep_page(tmp_path, unknown, ["world", "x"], [])
    assert [t["class"] for t in tables(page)] == [["sortable", "full"]]


def test_the_video_s_controls_sit_below_its_picture(site, tmp_path):
    sweep, video = site
    if video is None:
        pytest.skip("no mp4 writer installed (imageio-ffmpeg): no video")
    assert pages.video_size(video) == (64, 48)
    page = video.parent / pages.PAGE
    found = tags(page)
    (i,) = [k for k, (t, _) in enumerate(found) if t == "video"]
    tag, player = found[i - 1]  # the video's frame: the picture's size and the band below it
    assert tag == "div" and player["class"] == "player"
    assert player["style"] == f"--w: 64; --h: 48; --band: {pages.CONTROLS_BAND_PX}px"
    assert "controls" in found[i][1]
    # the rule that makes the video the band taller than its picture, the picture at its top
    css = pages._STYLE
    assert "height: calc(100cqw * var(--h) / var(--w) + var(--band))" in css
    assert "object-position: center top" in css and "object-fit: contain" in css
    assert pages.CONTROLS_BAND_PX >= 64  # Chromium's row of buttons and its timeline
    # a file that does not read as an mp4: the browser's plain player
    (tmp_path / "recall.mp4").write_bytes(b"\0\0\0\x10junkjunk")
    assert pages.video_size(tmp_path / "recall.mp4") is None
    plain = tags(pages.run_page(tmp_path, {}))
    assert not [a for t, a in plain if t == "div"] and [t for t, _ in plain if t == "video"]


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


def _column(browser, name: str, kind: str = "compact") -> list[str]:
    """The ``data-v`` of column ``name`` (its header's ``data-key``) of table ``kind``, top down."""
    return browser.execute_script(
        "var name = arguments[0], table = document.querySelector('table.sortable.' + arguments[1]);"
        "var heads = Array.from(table.tHead.rows[0].cells);"
        "var col = heads.findIndex(function (h) { return h.dataset.key === name; });"
        "return Array.from(table.tBodies[0].rows).map("
        "function (r) { return r.cells[col].getAttribute('data-v'); });",
        name,
        kind,
    )


def _click_header(browser, name: str, kind: str = "compact") -> None:
    from selenium.webdriver.common.by import By

    browser.find_element(By.CSS_SELECTOR, f'table.sortable.{kind} th[data-key="{name}"]').click()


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
    # every column, under "all columns": opened, its table sorts the same
    from selenium.webdriver.common.by import By

    browser.find_element(By.CSS_SELECTOR, "details.all > summary").click()
    _click_header(browser, "seed", "full")
    assert _column(browser, "seed", "full") == ["2", "9", "10"]
    _click_header(browser, "duration_s", "full")  # far right: the table scrolls to it
    values = [float(v) for v in _column(browser, "duration_s", "full")]
    assert values == sorted(values)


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


def test_in_chromium_the_video_s_controls_leave_its_picture_uncovered(site, browser):
    """The player is the band taller than the picture drawn in it, the picture at its top: the
    controls, drawn along the player's bottom, lie in the band."""
    sweep, video = site
    if video is None:
        pytest.skip("no mp4 writer installed (imageio-ffmpeg): no video")
    _open(browser, video.parent / pages.PAGE)
    box = browser.execute_async_script(
        "var done = arguments[arguments.length - 1];"
        "var v = document.querySelector('video');"
        "function report() { var r = v.getBoundingClientRect(), s = getComputedStyle(v);"
        " done([r.width, r.height, v.videoWidth, v.videoHeight, s.objectFit,"
        " s.objectPosition]); }"
        "v.preload = 'auto';"
        "if (v.readyState >= 1) { report(); } else {"
        " v.addEventListener('loadedmetadata', report); v.load(); }"
    )
    width, height, video_w, video_h, fit, position = box
    assert (video_w, video_h) == (64, 48) and width == pytest.approx(64, abs=0.5)
    picture = width * video_h / video_w  # drawn at the player's full width, at its top
    assert height - picture == pytest.approx(pages.CONTROLS_BAND_PX, abs=1)
    assert fit == "contain" and position == "50% 0%"
