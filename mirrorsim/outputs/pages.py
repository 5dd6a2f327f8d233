"""Pages to look at a run or a sweep in a browser: ``index.html`` in the folder itself.

A run's page shows its metrics as tables (each measure beside its controls and baselines, with its
unit and a one-line definition), every figure in the folder, the recall video playing in place when
there is one (``*.mp4``, its player's controls in a band below the picture, so that they cover none
of the caption the renderers draw along the frame's edges), the config it ran with
(``.hydra/config.yaml``) and links to its other files. A sweep's page shows the sweep figures and
the summary table, sortable by any column (click its header): a compact one first (the job's
identity and the world's headline measures, each with its controls and baselines beside it), then
every column under "all columns"; it links every run's page.

What each measure means is one table, :data:`MEASURES` (the worlds declare no units of their
own), with what drives each control's recall in :data:`DRIVERS`; a key the table lacks is explained
by the world's own declaration where there is one (a :attr:`~mirrorsim.world.World.sweep_figures`
label) and is otherwise shown without a definition. Definitions are tooltips (``<abbr title>``)
and columns or lists of text: they read without a script.

The pages are self-contained apart from the folder's own files: no stylesheet, script or font is
fetched from anywhere, every link is relative, so they read the same from ``file://`` as from a
server and survive the folder being moved. Everything put into them is HTML-escaped.
"""

from __future__ import annotations

import html
import json
import math
import shlex
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

from mirrorsim.store import atomic

PAGE = "index.html"

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.35em; } h2 { font-size: 1.1em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #f2f2f2; position: sticky; top: 0; }
td.text, th.text { text-align: left; }
td.def { white-space: normal; min-width: 22em; color: #444; }
th .unit { display: block; font-weight: normal; color: #666; font-size: 11px; }
abbr[title] { text-decoration: underline dotted #999; cursor: help; }
dl.defs { font-size: 13px; } dl.defs dt { font-weight: bold; float: left; clear: left;
  margin-right: 0.5em; } dl.defs dd { margin: 0 0 0.25em 0; }
details.all { margin-top: 1em; } details.all > summary { cursor: pointer; }
.scroll { overflow: auto; max-height: 75vh; border: 1px solid #ddd; }
table.sortable th { cursor: pointer; user-select: none; white-space: normal;
  vertical-align: bottom; }
table.sortable td.run { white-space: normal; min-width: 14em; max-width: 24em; }
table.sortable td:first-child { position: sticky; left: 0; background: #fff; }
table.sortable th:first-child { position: sticky; left: 0; z-index: 1; }
th[aria-sort=ascending]::after { content: " \\25B2"; }
th[aria-sort=descending]::after { content: " \\25BC"; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 12px; color: #555; }
video { max-width: 100%; background: #000; }
/* The recall videos write their caption along the picture's bottom (and top) edge, where the
   browser's player draws its controls. The player is made a band taller than the picture, the
   picture kept at its top: the controls sit in the band, below the caption. The frame is a
   container (its width in cqw) so that the band stays its height at any width. */
.player { container-type: inline-size; max-width: calc(var(--w) * 1px); }
.player video { display: block; width: 100%; max-width: none;
  height: calc(100cqw * var(--h) / var(--w) + var(--band));
  object-fit: contain; object-position: center top; }
.player video::-webkit-media-controls-panel { background-image: none; }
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


#: The height of the band below a video's picture that holds the player's controls, px (Chromium's
#: row of buttons and its timeline take about 64 px).
CONTROLS_BAND_PX = 72

#: What each ``metrics.json`` key means: per world (``""``: every world's), ``key -> (unit,
#: one-line definition)``; the unit is empty for what has none (a name, a flag). From the code
#: and docs that define them: the README's tables, docs/plugins.md ("What metrics holds"), the
#: worlds' ``measure`` (plugins/b21/energy.py, plugins/humanoid/score.py) and their READMEs,
#: mirrorsim/engine/mirror_activation.py. ``<measure>_<control>`` is the measure with that control
#: or baseline driving the recall (:data:`DRIVERS`), and needs no entry of its own.
MEASURES: dict[str, dict[str, tuple[str, str]]] = {
    "": {
        # the network's counts (mirrorsim/engine/scheduler.py)
        "nodes": ("nodes", "the attention network's nodes after learning, each hard-wired to a "
                  "motor schema"),
        "edges": ("edges", "the attention network's edges (connections between nodes) after "
                  "learning"),
        "record_steps": ("steps", "the recorded demonstration's steps (record phase)"),
        "gated_steps": ("steps", "the recorded steps in social context (the demonstrator in "
                        "sight): the ones learnt from, and the perception is fitted on"),
        "learn_steps": ("steps", "the stimuli replayed into the network in the learn phase"),
        "recall_steps": ("steps", "the recall's steps, all episodes together"),
        "recall_no_node_fraction": ("0-1", "fraction of recall steps no node recognised (the "
                                    "winner -1: the perception was novel)"),
        # mirrorsim/engine/mirror_activation.py, the README's "mirror activation" table
        "mirror_index": ("0-1", "share of recall steps whose own-body node is the "
                         "demonstrator's node (neither -1)"),
        "mirror_index_lag": ("0-1", "the same, the own-body node any of the demonstrator's "
                             "nodes of the last mirror_lag_steps steps"),
        "mirror_lag_steps": ("steps", "the imitator's measured tracking lag: the shift that "
                             "best aligns its perceived self with the perceived demonstrator "
                             "(0-500 steps)"),
        "mirror_index_chance": ("0-1", "what mirror_index would be for two independent "
                                "sequences with the same node frequencies"),
        "mirror_self_no_node_fraction": ("0-1", "share of recall steps whose own body wins no "
                                         "node"),
        # the phase timings (mirrorsim/engine/scheduler.py, app.py, render.py)
        "record_s": ("s", "wall-clock time of the record phase (the demonstration)"),
        "learn_s": ("s", "wall-clock time of the learn phase (the network's replay)"),
        "recall_s": ("s", "wall-clock time of the recall under the learned network"),
        "controls_s": ("s", "wall-clock time of the controls' recalls"),
        "baselines_s": ("s", "wall-clock time of the baselines' recalls"),
        "render_s": ("s", "wall-clock time of drawing the world's pictures and the video"),
        "duration_s": ("s", "wall-clock time of the whole run"),
        # the run's identity (mirrorsim/application/execute.py)
        "world": ("", "the world plug-in (+world=...)"),
        "seed": ("", "the run's seed: the perception noise and everything in recall"),
        "record_seed": ("", "the seed of the recorded demonstration (world.record_seed): runs "
                        "with the same world config and record seed replay the same recording"),
        "novelty": ("", "the attention network's novelty (activity) threshold a_T, in (0, 1): "
                    "an input whose activity at its winner is below it is novel "
                    "(attention.novelty)"),
        "attention": ("", "the attention network plug-in (attention=...)"),
        "schema": ("", "the motor schema plug-in (schema=...)"),
        "inverse_model": ("", "the inverse model plug-in (inverse_model=...)"),
        "recall_mode": ("", "watch: the paper's protocol (the humanoid's demonstrator performs "
                        "again and the imitator follows what it sees); solo: the network "
                        "recognises the imitator's own state (world.recall.mode)"),
        "controls": ("", "the controls recalled beside the learned network (their measures: "
                     "<measure>_<control>)"),
        "baselines": ("", "the baselines run under the same protocol, the world's and the "
                      "behaviour-cloning ones (baselines=[...]; their measures: "
                      "<measure>_<baseline>)"),
        "dataset": ("", "the recording's file, cached by world config hash and record seed "
                    "(in datasets_dir, else a sweep's own folder, else runs/datasets/)"),
        "dataset_recorded": ("", "true: this run recorded the demonstration; false: it replayed "
                             "the cached recording"),
        "config_hash": ("", "the run's config identity: a re-run of another config into its "
                        "folder is refused"),
        "complete": ("", "the run finished (metrics.json is written last)"),
    },
    # plugins/b21/energy.py, plugins/b21/README.md ("Energy"); means over the recall episodes
    "b21": {
        "energy": ("units", "steps in the energy band (rim 0.10-0.60 m from a wall, heading "
                   "within 20 deg of parallel to it) minus avoidance_penalty (10) per avoidance "
                   "trigger; mean over recall episodes (plugins/b21/energy.py)"),
        "energy_raw": ("units", "steps in the energy band, before the avoidance penalty; mean "
                       "over recall episodes"),
        "avoidance_triggers": ("per episode", "obstacle-avoidance onsets (the step the "
                               "avoidance takes over), mean over recall episodes"),
        "interrupts": ("per episode", "interrupts (at every interrupt_every steps the robot "
                       "turns in place away from its nearer side wall, then drives forward), "
                       "mean over recall episodes"),
        "energy_steps_fraction": ("0-1", "fraction of the steps outside interrupts that earned "
                                  "a unit of energy"),
    },
    # plugins/humanoid/score.py, plugins/humanoid/README.md ("Measures"); over recall episodes
    "humanoid": {
        "wrist_distance": ("m", "mean distance between the imitator's and the demonstrator's "
                           "right wrist, each in its own torso frame, over steps and recall "
                           "episodes"),
        "wrist_distance_window": ("m", "the same against the closest of the demonstrator's "
                                  "last W (world.distance_window) wrist positions: forgives "
                                  "the imitator's lag"),
        "score": ("points", "the imitator's goal points: 1 each for A pick-up, B drink, C "
                  "put-down, + world.bonus for all three; mean over recall episodes"),
        "demonstrator_score": ("points", "the same points for the demonstrator"),
        "scaled_score": ("ratio", "the imitator's goal points over the demonstrator's (score / "
                         "demonstrator_score; 0 if the demonstrator scored 0; can exceed 1) "
                         "(plugins/humanoid/score.py)"),
        "goal_a": ("0-1", "the imitator's share of recall episodes reaching goal A (picked up)"),
        "goal_b": ("0-1", "the imitator's share of recall episodes reaching goal B (drunk)"),
        "goal_c": ("0-1", "the imitator's share of recall episodes reaching goal C (put down)"),
        "no_winner_fraction": ("0-1", "share of recall steps with no winning node (winner -1)"),
    },
}  # fmt: skip

#: What drives the recall a ``<measure>_<name>`` key measures: the controls (the README's
#: "Controls" table; the constant targets from the worlds' ``constant_controls`` comments) and
#: the baselines (plugins/b21/README.md).
DRIVERS: dict[str, str] = {
    "learned": "the learned network (the mirror system)",
    "shuffled": "control: the same network, its node -> schema coupling permuted (a seeded "
    "derangement)",
    "nearest": "control, no network: the nearest learnt stimulus, recognised with the same "
    "novelty threshold",
    "snapshot": "control, no network: a random recorded in-context stimulus",
    "nowall": "control, one constant target: every sonar hears nothing",
    "wallleft": "control, one constant target: a wall on the left at the demonstrator's "
    "distance, the robot parallel to it",
    "rest": "control, one constant target: the demonstrator's start posture, still, its glass "
    "on the table",
    "handcrafted": "baseline: the hand-crafted wall follower",
    "random": "baseline: random wandering",
    # mirrorsim/cloning/ (issue 23): trained on the steps the network learnt from, as it saw them
    "bc_knn": "baseline, behaviour cloning: k nearest neighbours (cloning.k) of the perceived "
    "in-context steps; the b21's own command while following, the humanoid's demonstrated state "
    "cloning.lead steps ahead, a target for the same inverse model",
    "bc_mlp": "baseline, behaviour cloning: a perceptron of one hidden layer (cloning.hidden "
    "units, scikit-learn, seeded) on the same steps and outputs as bc_knn",
}


def _world_class(world: str) -> Any:
    """The registered class of world ``world``, or None (not registered, or no plug-ins load).

    Takes the registry the process has loaded already where there is one (a run's, with its
    plug-in paths), so that writing a page never loads the plug-ins again."""
    if not world:
        return None
    try:
        from mirrorsim.application import assembly

        reg = assembly.loaded_registry()
        return reg.get("world", world).factory
    except Exception:  # a page is written whatever the plug-ins do
        return None


def headline_measures(world: str) -> tuple[str, ...]:
    """The measures a world puts first (:attr:`~mirrorsim.world.World.headline_measures`, else
    its sweep figures' measures), as the run's one-line summary does; empty for an unknown
    world."""
    cls = _world_class(world)
    declared = tuple(getattr(cls, "headline_measures", ()) or ())
    if declared:
        return declared
    figures = getattr(cls, "sweep_figures", None) or {}
    return tuple(dict.fromkeys(spec.measure for spec in figures.values()))


def _declared(key: str, world: str) -> tuple[str, str] | None:
    table = MEASURES.get(world, {})
    if key in table:
        return table[key]
    if key in MEASURES[""]:
        return MEASURES[""][key]
    for spec in (getattr(_world_class(world), "sweep_figures", None) or {}).values():
        if spec.measure == key:  # the world's own words: its figure's axis label
            return "", spec.label
    return None


def describe(key: str, world: str = "", names: Sequence[str] = ()) -> tuple[str, str]:
    """``(unit, definition)`` of a ``metrics.json`` key for a run of ``world``; ``("", "")`` for
    a key nothing defines.

    ``<measure>_<name>``, ``name`` one of ``names`` (the run's controls and baselines) or of
    :data:`DRIVERS`, is the measure with ``name`` driving the recall. A key ending in ``_s``
    is a timing, in s."""
    found = _declared(key, world)
    if found is not None:
        return found
    for name in sorted({*names, *DRIVERS}, key=len, reverse=True):
        base = key[: -len(name) - 1]
        if key.endswith(f"_{name}") and base:
            unit, definition = describe(base, world)
            if definition:
                driver = DRIVERS.get(name, f"the control or baseline {name}")
                return unit, f"{base} with {name} driving ({driver}): {definition}"
    if key.endswith("_s"):
        return "s", "wall-clock time"
    return "", ""


def _explained(key: str, world: str, names: Sequence[str] = (), wrap: bool = False) -> str:
    """``key`` as HTML: an ``<abbr>`` whose tooltip is its unit and definition, where it has one;
    ``wrap``: the name may break after its underscores (a table's narrow header)."""
    unit, definition = describe(key, world, names)
    text = esc(key).replace("_", "_<wbr>") if wrap else esc(key)
    if not definition:
        return text
    tip = f"{definition} [{unit}]" if unit else definition
    return f'<abbr title="{esc(tip)}">{text}</abbr>'


def _world_of(rows: Sequence[Mapping[str, Any]]) -> str:
    worlds = {str(r.get("world", "")) for r in rows}
    return worlds.pop() if len(worlds) == 1 else ""


# -- a video's picture size, from the mp4 itself -------------------------------------------------


def _children(f, start: int, end: int) -> list[tuple[bytes, int, int]]:
    """The ISO media boxes between ``start`` and ``end`` of ``f``: ``(type, body start, end)``."""
    out = []
    while start + 8 <= end:
        f.seek(start)
        size, kind = struct.unpack(">I4s", f.read(8))
        body = start + 8
        if size == 1:
            size, body = struct.unpack(">Q", f.read(8))[0], start + 16
        elif size == 0:
            size = end - start
        if size < body - start or start + size > end:
            break
        out.append((kind, body, start + size))
        start += size
    return out


def video_size(path: Path) -> tuple[int, int] | None:
    """The picture's width and height of an mp4 (its first video track's ``tkhd``, px), or None
    where the file does not read as one."""
    try:
        with open(path, "rb") as f:
            end = f.seek(0, 2)
            for kind, body, stop in _children(f, 0, end):
                if kind != b"moov":
                    continue
                for trak, tbody, tstop in _children(f, body, stop):
                    if trak != b"trak":
                        continue
                    for tkhd, hbody, hstop in _children(f, tbody, tstop):
                        if tkhd == b"tkhd" and hstop - hbody >= 84:
                            f.seek(hstop - 8)  # width, height: the last two 16.16 numbers
                            w, h = (v >> 16 for v in struct.unpack(">II", f.read(8)))
                            if w and h:  # not an audio track's
                                return w, h
    except (OSError, struct.error):
        return None
    return None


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


def _video_block(path: Path) -> str:
    """A video playing in place, its controls in a band below the picture (the caption the
    renderers draw along the frame's bottom stays uncovered); a video whose size does not read
    gets the browser's plain player."""
    video = f'<video controls muted playsinline preload="metadata" src="{href(path.name)}"></video>'
    size = video_size(path)
    if size is not None:
        w, h = size
        style = f"--w: {w}; --h: {h}; --band: {CONTROLS_BAND_PX}px"
        video = f'<div class="player" style="{style}">{video}</div>'
    return f"<figure>{video}<figcaption>{esc(path.name)}</figcaption></figure>"


def _headline_note(first: Sequence[str]) -> str:
    if not first:
        return ""
    plural = "s" if len(first) > 1 else ""
    return f"The world's headline measure{plural} first: {esc(', '.join(first))}."


def _measures_table(
    rows: Sequence[Sequence[Any]], columns: Sequence[str], world: str, names: Sequence[str]
) -> list[str]:
    """The run's measure matrix as HTML: the measure (its definition its tooltip) and its unit,
    its value per recall (each column's header says what drives it), then its definition."""
    heads = "".join(f"<th>{_driver(c)}</th>" for c in columns)
    out = [
        '<table class="measures"><thead><tr><th class="text">measure</th><th class="text">unit'
        f'</th>{heads}<th class="text">what it is</th></tr></thead><tbody>'
    ]
    for row in rows:
        key = str(row[0])
        unit, definition = describe(key, world, names)
        out.append(
            f'<tr><td class="text" data-v="{esc(key)}">{_explained(key, world, names)}</td>'
            f'<td class="text unit">{esc(unit)}</td>{"".join(_cell(v) for v in row[1:])}'
            f'<td class="text def">{esc(definition)}</td></tr>'
        )
    out.append("</tbody></table>")
    return out


def _driver(name: str) -> str:
    """A control's or baseline's name as a header, what drives its recall the tooltip."""
    what = DRIVERS.get(name)
    return f'<abbr title="{esc(what)}">{esc(name)}</abbr>' if what else esc(name)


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
    names = columns[1:]
    videos, figures = _videos(folder), _figures(folder)
    if videos:
        body.append("<h2>Recall</h2>")
        body.extend(_video_block(path) for path in videos)
    if rows:
        first = [k for k in headline_measures(str(world)) if any(r[0] == k for r in rows)]
        rows.sort(key=lambda r: first.index(r[0]) if r[0] in first else len(first))
        body.append("<h2>Measures</h2>")
        body.append(
            '<p class="muted">Each measure of the recall under the learned network, and under '
            "the same protocol with the baselines and the controls (the columns: point at a "
            "name for what drives its recall), with its unit and, on the right, what it is. "
            f"{_headline_note(first)}</p>"
        )
        body.extend(_measures_table(rows, columns, str(world), names))
    if figures:
        body.append("<h2>Figures</h2>")
        body.extend(_figure_block(folder, figures))
    if rest:
        body.append("<h2>Run</h2>")
        body.append(
            '<table class="values"><thead><tr><th class="text">key</th><th class="text">unit'
            '</th><th>value</th><th class="text">what it is</th></tr></thead><tbody>'
        )
        for k in rest:
            unit, definition = describe(k, str(world), names)
            body.append(
                f'<tr>{_cell(k, text=True)}<td class="text unit">{esc(unit)}</td>'
                f'{_cell(metrics[k])}<td class="text def">{esc(definition)}</td></tr>'
            )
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


#: The job's identity in a sweep's compact table, where the columns have them.
IDENTITY = ("world", "novelty", "seed", "nodes")


def _references(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The sweep's baselines and controls, in the runs' order (baselines first, as a run's
    summary line has them)."""
    found: dict[str, None] = {}
    for row in rows:
        for key in ("baselines", "controls"):
            value = row.get(key)
            if isinstance(value, list | tuple):
                found.update((str(n), None) for n in value)
    return list(found)


def compact_columns(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> list[str]:
    """A sweep table's compact view: the job's identity (:data:`IDENTITY`; the world only where
    the sweep has several), then each world's headline measure (:func:`headline_measures`) with
    its baselines and controls beside it (``<measure>_<name>``), of those in ``columns``. Empty
    when no world names a headline measure that is there, or when it would be every column."""
    names = _references(rows)
    worlds = sorted({str(r.get("world", "")) for r in rows})
    identity = [c for c in IDENTITY if c in columns and (c != "world" or len(worlds) > 1)]
    measures = [m for w in worlds for m in headline_measures(w) if m in columns]
    if not measures:
        return []
    picked = dict.fromkeys(identity)
    for m in dict.fromkeys(measures):
        picked[m] = None
        suffixed = [f"{m}_{n}" for n in names] or [
            c for c in columns if c.startswith(f"{m}_") and c[len(m) + 1 :] in DRIVERS
        ]
        picked.update((c, None) for c in suffixed if c in columns)
    out = list(picked)
    return out if len(out) < len(columns) else []


def _runs_table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    world: str,
    names: Sequence[str],
    kind: str,
) -> list[str]:
    """The summary table, sortable: the run's link, then ``columns``; each header its unit
    under it and its definition its tooltip (``data-key``: the column's key)."""
    heads = ['<th class="text" data-key="run">run</th>']
    for c in columns:
        unit = describe(c, world, names)[0]
        under = f'<span class="unit">{esc(unit)}</span>' if unit else ""
        heads.append(
            f'<th data-key="{esc(c)}">{_explained(c, world, names, wrap=True)}{under}</th>'
        )
    out = [
        f'<div class="scroll"><table class="sortable {kind}"><thead><tr>{"".join(heads)}</tr>'
        "</thead><tbody>"
    ]
    for row in rows:
        rel = str(row.get("run_dir", ""))
        text = esc(rel).replace(",", ",<wbr>")  # Hydra's names: a=1,b=2,... break at commas
        link = f'<a href="{href(Path(rel) / PAGE)}">{text}</a>'
        link = f'<td class="text run" data-v="{esc(rel)}">{link}</td>'
        out.append(f"<tr>{link}{''.join(_cell(row.get(c)) for c in columns)}</tr>")
    out.append("</tbody></table></div>")
    return out


def _definitions(columns: Sequence[str], world: str, names: Sequence[str]) -> list[str]:
    """What the compact table's columns are, as a list to read (no tooltip needed): each
    measure once, then each control and baseline beside it."""
    measures = [c for c in columns if not any(c.endswith(f"_{n}") for n in names)]
    drivers = [n for n in names if any(c.endswith(f"_{n}") for c in columns)]
    items = []
    for key in measures:
        unit, definition = describe(key, world, names)
        if definition:
            unit = f" [{esc(unit)}]" if unit else ""
            items.append(f"<dt>{esc(key)}</dt><dd>{esc(definition)}{unit}</dd>")
    for name in drivers:
        what = DRIVERS.get(name, "")
        what = f" ({esc(what)})" if what else ""
        items.append(
            f"<dt>&hellip;_{esc(name)}</dt><dd>the same measure with {esc(name)} driving the "
            f"recall{what}</dd>"
        )
    if not items:
        return []
    return [
        '<details class="defs" open><summary>What the columns are</summary>'
        f'<dl class="defs">{"".join(items)}</dl></details>'
    ]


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
    world = _world_of(rows)
    names = _references(rows)
    compact = compact_columns(rows, columns)
    body.append("<h2>Runs</h2>")
    body.append(
        '<p class="muted">One row per finished run. Click a column&rsquo;s header to sort by '
        "it (again: the other way); point at it for what it is; the run's name opens its own "
        "page.</p>"
    )
    if compact:
        csv = (folder / "summary.csv").is_file()
        also = f', and in <a href="{href("summary.csv")}">summary.csv</a>' if csv else ""
        body.append(
            f'<p class="muted">The compact view: {len(compact)} of the {len(columns)} columns, '
            "the job's identity and the world's headline measures, each with its controls and "
            f"baselines beside it. Every column is under <i>all columns</i> below{also}.</p>"
        )
        body.extend(_runs_table(rows, compact, world, names, "compact"))
        body.extend(_definitions(compact, world, names))
        body.append(f'<details class="all"><summary>All columns ({len(columns)})</summary>')
    body.extend(_runs_table(rows, columns, world, names, "full"))
    if compact:
        body.append("</details>")
    return atomic.write_bytes(folder / PAGE, _page(title, body, _SORT_SCRIPT))
