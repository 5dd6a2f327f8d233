"""The same command in two checkouts, timed in turn: today's code against a baseline commit.

    git worktree add /tmp/base <commit>
    python3 -m venv /tmp/basevenv && /tmp/basevenv/bin/pip install -e '/tmp/base[dev]'
    .venv/bin/python benchmarks/ab_trees.py --base /tmp/base \
        --base-python /tmp/basevenv/bin/python --rounds 3 -- mirrorsim -m +experiment=fig9 \
        'hydra.sweep.dir=/tmp/ab/{tree}-{round}'

Each round runs the command in the baseline, then here (``{tree}`` in an argument becomes
``base`` or ``new``, ``{round}`` the round: give sweeps their own folders so neither reads the
other's results), each from its own checkout with its own interpreter's scripts. Prints each
wall time, each command's last output lines, and the median ratio new / base. Run it on an
otherwise idle machine: the two trees share the cores.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _command(argv: list[str], python: Path, tree: str, rnd: int) -> list[str]:
    argv = [a.replace("{tree}", tree).replace("{round}", str(rnd)) for a in argv]
    first = argv[0]
    if first == "python":
        return [str(python), *argv[1:]]
    beside = python.parent / first  # a console script of that interpreter's environment
    return [str(beside) if beside.exists() else (shutil.which(first) or first), *argv[1:]]


def _timed(argv: list[str], cwd: Path, tail: int) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"ab_trees: {' '.join(argv)} in {cwd} failed ({proc.returncode}):\n{proc.stderr}")
    lines = (proc.stdout + proc.stderr).strip().splitlines()
    return wall, "\n".join(lines[-tail:])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, required=True, help="the baseline checkout")
    parser.add_argument("--base-python", type=Path, required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--tail", type=int, default=4, help="output lines shown per run")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    argv = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not argv:
        parser.error("give the command after --")
    here = Path(__file__).resolve().parents[1]
    trees = {"base": (args.base.resolve(), args.base_python), "new": (here, Path(sys.executable))}
    walls: dict[str, list[float]] = {"base": [], "new": []}
    os.environ.setdefault("MUJOCO_GL", "disable")
    for rnd in range(args.rounds):
        for name, (cwd, python) in trees.items():
            wall, out = _timed(_command(argv, python, name, rnd), cwd, args.tail)
            walls[name].append(wall)
            print(f"round {rnd} {name}: {wall:.2f} s\n  " + out.replace("\n", "\n  "), flush=True)
    base, new = (statistics.median(walls[k]) for k in ("base", "new"))
    print(f"median wall: base {base:.2f} s, new {new:.2f} s; new / base = {new / base:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
