"""Pages to look at a run or a sweep in a browser: ``index.html`` in the folder itself.

A run's page shows its metrics as tables (each measure beside its controls and baselines), every
figure in the folder, the recall video playing in place when there is one (``*.mp4``), the config
it ran with (``.hydra/config.yaml``) and links to its other files. A sweep's page shows the summary
table, sortable by any column (click its header), the sweep figures, and links every run's page.

The pages are self-contained apart from the folder's own files: no stylesheet, script or font is
fetched from anywhere, every link is relative, so they read the same from ``file://`` as from a
server and survive the folder being moved. Everything put into them is HTML-escaped.
"""

from __future__ import annotations

import html
import json
import math
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

from mirrorsim import atomic

PAGE = "index.html"

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.35em; } h2 { font-size: 1.1em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #f2f2f2; position: sticky; top: 0; }
td.text, th.text { text-align: left; }
.scroll { overflow: auto; max-height: 75vh; border: 1px solid #ddd; }
table.sortable th { cursor: pointer; user-select: none; }
table.sortable td:first-child { position: sticky; left: 0; background: #fff; }
table.sortable th:first-child { position: sticky; left: 0; z-index: 1; }
th[aria-sort=ascending]::after { content: " \\25B2"; }
th[aria-sort=descending]::after { content: " \\25BC"; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 12px; color: #555; }
video { max-width: 100%; background: #000; }
pre { background: #f7f7f7; padding: 0.6em; overflow: auto; font-size: 12px; }
.muted { color: #666; }
"""

#: Click a header: sort its column ascending, again: descending. A column whose every filled cell
#: is a number sorts numerically, else as text; empty cells go last either way.
_SORT_SCRIPT = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  var heads = table.tHead.rows[0].cells;
  Array.prototype.forEach.call(heads, function (th, col) {
    function sort() {
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var ascending = th.getAttribute("aria-sort") !== "ascending";
      var value = function (row) { return row.cells[col].getAttribute("data-v"); };
      var numeric = rows.every(function (r) {
        var v = value(r);
        return v === "" || !isNaN(Number(v));
      });
      rows.sort(function (a, b) {
        var x = value(a), y = value(b);
        if (x === "" || y === "") { return (x === "") - (y === ""); }
        var c = numeric ? Number(x) - Number(y) : x.localeCompare(y);
        return ascending ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
      Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
    }
    th.tabIndex = 0;
    th.addEventListener("click", sort);
    th.addEventListener("keydown", function (e) { if (e.key === "Enter") { sort(); } });
  });
});
"""


def esc(value: Any) -> str:
    """``value`` as text, HTML-escaped (quotes too: safe in attributes)."""
    return html.escape(str(value), quote=True)


def href(relative: str | Path) -> str:
    """A relative link to a file, percent-encoded (run folders are named ``a=1,b=2``), escaped."""
    return esc(quote(Path(relative).as_posix()))


def shown(value: Any) -> str:
    """How a value reads in a table: 4 significant digits for floats, lists joined."""
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value).lower()
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(shown(v) for v in value)
    if isinstance(value, dict):
        return json.dumps(value, sort_keys=True, default=str)
    return str(value)


def sort_value(value: Any) -> str:
    """What the sorting script compares: the exact number (``Infinity`` for inf), else the text;
    empty for a missing value or NaN."""
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value).lower()
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        return repr(value) if math.isfinite(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, int):
        return str(value)
    return shown(value)


def _cell(value: Any, text: bool = False) -> str:
    exact = f' title="{esc(value)}"' if isinstance(value, float) else ""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    cls = ' class="text"' if text or not number else ""
    return f'<td{cls} data-v="{esc(sort_value(value))}"{exact}>{esc(shown(value))}</td>'


def _page(title: str, body: Sequence[str], script: str = "") -> bytes:
    tail = f"<script>{script}</script>\n" if script else ""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{esc(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + f"\n{tail}</body>\n</html>\n"
    ).encode()


def _visible(path: Path) -> bool:
    # not a temporary file of an atomic write in progress (".name.xyz.tmp", "x.tmp.png")
    return path.is_file() and not path.name.startswith(".") and ".tmp" not in path.name


def _figures(folder: Path) -> list[Path]:
    return sorted(p for p in folder.glob("*.png") if _visible(p))


def _videos(folder: Path) -> list[Path]:
    return sorted(
        (p for p in folder.glob("*.mp4") if _visible(p)), key=lambda p: p.name != "recall.mp4"
    )


def _figure_block(folder: Path, figures: Sequence[Path]) -> list[str]:
    out = []
    for path in figures:
        rel = path.relative_to(folder)
        out.append(
            f'<figure><a href="{href(rel)}"><img src="{href(rel)}" alt="{esc(path.stem)}"></a>'
            f"<figcaption>{esc(rel.as_posix())}</figcaption></figure>"
        )
    return out


def measure_table(metrics: Mapping[str, Any]) -> tuple[list[str], list[list[Any]], list[str]]:
    """The run's measures as a matrix: one row per measure, its value under the learned network,
    then under each baseline and control (``<measure>_<name>``).

    Returns:
        The column names (``learned`` first), the rows (the measure's name first) and the keys
        left over for the plain key/value table.
    """
    names = [str(n) for n in (*(metrics.get("baselines") or ()), *(metrics.get("controls") or ()))]
    suffixed = {f"{k}_{n}" for k in metrics for n in names}
    measures = sorted(
        k
        for k, v in metrics.items()
        if isinstance(v, int | float)
        and not isinstance(v, bool)
        and k not in suffixed
        and any(f"{k}_{n}" in metrics for n in names)
    )
    used = set(measures) | {f"{k}_{n}" for k in measures for n in names}
    rows = [[k, metrics[k], *(metrics.get(f"{k}_{n}") for n in names)] for k in measures]
    rest = sorted(k for k in metrics if k not in used)
    return ["learned", *names], rows, rest


def _command(folder: Path) -> str | None:
    """The command line that runs this run again, from Hydra's ``.hydra/overrides.yaml``."""
    import yaml

    try:
        overrides = yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text())
    except (OSError, ValueError, yaml.YAMLError):
        return None
    if not isinstance(overrides, list):
        return None
    return "mirrorsim " + " ".join(shlex.quote(str(o)) for o in overrides)


def run_page(run_dir: Path, metrics: Mapping[str, Any] | None = None) -> Path:
    """Write ``run_dir/index.html`` for a run: its metrics, figures, video, config and files.

    ``metrics`` defaults to the folder's ``metrics.json``; the page lists the figures and videos
    that are in the folder now (write it again when more are added). Returns the page's path.
    """
    folder = Path(run_dir)
    if metrics is None:
        try:
            metrics = json.loads((folder / "metrics.json").read_text())
        except (OSError, ValueError):
            metrics = {}
    world = metrics.get("world", "")
    title = f"mirrorsim run: {world}, seed {metrics.get('seed')}, novelty {metrics.get('novelty')}"
    body = [f"<h1>{esc(title)}</h1>", f'<p class="muted">{esc(folder.name)}</p>']
    if (folder.parent / PAGE).is_file():
        body.append(f'<p><a href="../{PAGE}">&larr; the sweep this run belongs to</a></p>')
    columns, rows, rest = measure_table(metrics)
    videos, figures = _videos(folder), _figures(folder)
    if videos:
        body.append("<h2>Recall</h2>")
        for path in videos:
            body.append(
                f'<figure><video controls muted playsinline preload="metadata" '
                f'src="{href(path.name)}"></video><figcaption>{esc(path.name)}</figcaption></figure>'
            )
    if rows:
        body.append("<h2>Measures</h2>")
        body.append(
            '<p class="muted">Each measure of the recall under the learned network, and under '
            "the same protocol with the baselines and the controls.</p>"
        )
        head = "".join(f"<th>{esc(c)}</th>" for c in ["measure", *columns])
        lines = [
            f"<tr>{_cell(r[0], text=True)}{''.join(_cell(v) for v in r[1:])}</tr>" for r in rows
        ]
        body.append(f'<table class="measures"><thead><tr>{head}</tr></thead><tbody>')
        body.extend(lines)
        body.append("</tbody></table>")
    if figures:
        body.append("<h2>Figures</h2>")
        body.extend(_figure_block(folder, figures))
    if rest:
        body.append("<h2>Run</h2>")
        body.append('<table class="values"><tbody>')
        body.extend(f"<tr>{_cell(k, text=True)}{_cell(metrics[k])}</tr>" for k in rest)
        body.append("</tbody></table>")
    command = _command(folder)
    config = folder / ".hydra" / "config.yaml"
    if command or config.is_file():
        body.append("<h2>Config</h2>")
        if command:
            body.append(f"<p>The same run again:</p><pre>{esc(command)}</pre>")
        if config.is_file():
            text = config.read_text(errors="replace")
            link = f'<a href="{href(".hydra/config.yaml")}">.hydra/config.yaml</a>'
            body.append(f"<details open><summary>The composed config: {link}</summary>")
            body.append(f"<pre>{esc(text)}</pre></details>")
    others = sorted(
        p.relative_to(folder)
        for p in [*folder.iterdir(), *(folder / ".hydra").glob("*")]
        if _visible(p)
    )
    others = [p for p in others if p.name != PAGE and p.suffix not in (".png", ".mp4")]
    if others:
        body.append("<h2>Files</h2><ul>")
        body.extend(f'<li><a href="{href(p)}">{esc(p.as_posix())}</a></li>' for p in others)
        body.append("</ul>")
    return atomic.write_bytes(folder / PAGE, _page(title, body))


def sweep_page(
    sweep_dir: Path,
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    figures: Sequence[Path],
    note: str = "",
    picked: Mapping[str, Sequence[str]] | None = None,
) -> Path:
    """Write ``sweep_dir/index.html``: the sweep figures and the summary table, sortable.

    Args:
        sweep_dir: the sweep folder.
        rows: the runs' metrics, each with its ``run_dir`` relative to ``sweep_dir``, in the
            table's first order.
        columns: the table's columns (after the run's link).
        figures: the sweep's figures, in the folder.
        note: how complete the sweep is ("6 of 6 jobs done").
        picked: per world, the pair figure's runs (``run_dir`` of the best, of the poor one).

    Returns:
        The page's path.
    """
    folder = Path(sweep_dir)
    title = f"mirrorsim sweep: {folder.name}"
    body = [f"<h1>{esc(title)}</h1>"]
    if note:
        body.append(f"<p>{esc(note)}.</p>")
    files = [n for n in ("summary.csv", "multirun.yaml") if (folder / n).is_file()]
    if files:
        body.append("<p>" + " &middot; ".join(f'<a href="{href(n)}">{esc(n)}</a>' for n in files))
    if figures:
        body.append("<h2>Figures</h2>")
        body.extend(_figure_block(folder, [Path(f) for f in figures]))
    for world, runs in (picked or {}).items():
        links = ", ".join(
            f'the {role} run <a href="{href(Path(d) / PAGE)}">{esc(d)}</a>'
            for role, d in zip(("best", "poor"), runs, strict=False)
        )
        body.append(f"<p>{esc(world)}, the pair figure's runs: {links}.</p>")
    body.append("<h2>Runs</h2>")
    body.append(
        '<p class="muted">One row per finished run. Click a column&rsquo;s header to sort by '
        "it (again: the other way); the run's name opens its own page.</p>"
    )
    head = '<th class="text">run</th>' + "".join(f"<th>{esc(c)}</th>" for c in columns)
    body.append(
        f'<div class="scroll"><table class="sortable"><thead><tr>{head}</tr></thead><tbody>'
    )
    for row in rows:
        rel = str(row.get("run_dir", ""))
        link = f'<a href="{href(Path(rel) / PAGE)}">{esc(rel)}</a>'
        link = f'<td class="text" data-v="{esc(rel)}">{link}</td>'
        body.append(f"<tr>{link}{''.join(_cell(row.get(c)) for c in columns)}</tr>")
    body.append("</tbody></table></div>")
    return atomic.write_bytes(folder / PAGE, _page(title, body, _SORT_SCRIPT))
