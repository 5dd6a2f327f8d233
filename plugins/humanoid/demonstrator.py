"""The demonstrator's hand-crafted skill: a scripted sequence of postural targets.

The script (``SCRIPT``) visits via points in joint space; between two via points the PID target
follows a minimum-jerk blend, and a "hold" keeps a via point. Attachment is desired from the grasp
hold until the release hold. The nominal durations add up to 3000 steps (6 s at dt = 0.002 s) and
are scaled to the episode's length.

====  ==========  ============================================  ======  =========
 seg  via point   what                                          steps   attach
====  ==========  ============================================  ======  =========
 0    start       hold the start posture                        150     no
 1    pregrasp    approach: wrist behind and above the glass    350     no
 2    grasp       wrist at the glass                            250     no
 3    grasp       hold: grasp (attach within 4 cm)              100     yes
 4    lift        glass 15 cm above its spot                    250     yes
 5    drink       glass at the mouth, head tilted back          300     yes
 6    drink       hold: 'drink'                                 300     yes
 7    above       glass 8 cm above its spot                     300     yes
 8    putdown     glass 1.2 cm above its spot                   250     yes
 9    putdown     hold                                          100     yes
10    putdown     hold: release (detach within 4 cm of spot)    50      no
11    retreat     move away: wrist behind and above the glass   250     no
12    start       back to the start posture                     350     no
====  ==========  ============================================  ======  =========

The right arm's via points come from a small inverse-kinematics search
(:func:`solve_via_points`: :func:`scipy.optimize.least_squares` over the four right-arm joints,
on the model itself, with a light pull towards the previous via point and, for the put-down,
towards the grasp's forearm direction so the glass lands upright); the neck and left arm angles
are set by hand. The solution is kept in :mod:`.via_points` (solving costs ~0.3 s in every
process, every worker of a sweep); a test solves again and compares, and
``python -m _mirrorsim_plugins.humanoid.demonstrator`` rewrites it after a change.

Noise (per episode, from the episode's generator): every via point but the start gets Gaussian
noise of ``posture_noise`` rad on each joint, and every segment's duration is scaled by
``exp(timing_noise * N(0, 1))`` before all are rescaled to the episode's length. With both at 0 the
demonstrator always picks up, drinks and puts down.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from . import model as M

#: (via point, nominal steps, attachment desired); a segment moves from the previous via point.
SCRIPT: tuple[tuple[str, int, bool], ...] = (
    ("start", 150, False),
    ("pregrasp", 350, False),
    ("grasp", 250, False),
    ("grasp", 100, True),
    ("lift", 250, True),
    ("drink", 300, True),
    ("drink", 300, True),
    ("above", 300, True),
    ("putdown", 250, True),
    ("putdown", 100, True),
    ("putdown", 50, False),
    ("retreat", 250, False),
    ("start", 350, False),
)
NOMINAL_STEPS = sum(s for _, s, _ in SCRIPT)
#: What each segment of ``SCRIPT`` shows, in the task's words (the demonstration figure's labels).
SEGMENT_PHASES = (
    "rest",
    "reach",
    "reach the glass",
    "grasp",
    "lift",
    "to the mouth",
    "drink",
    "lower",
    "put down",
    "put down",
    "release",
    "move away",
    "back to rest",
)
assert len(SEGMENT_PHASES) == len(SCRIPT)

ARM = slice(3, 7)  # the right arm's joints in a humanoid's 11-vector
_NECK = {  # neck (x, y, z) at each via point: look down at the glass, tilt back to drink
    "start": (0.0, 0.1, 0.0),
    "pregrasp": (0.0, 0.45, -0.1),
    "grasp": (0.0, 0.5, -0.15),
    "lift": (0.0, 0.3, -0.1),
    "drink": (0.0, -0.2, 0.0),
    "above": (0.0, 0.45, -0.1),
    "putdown": (0.0, 0.5, -0.15),
    "retreat": (0.0, 0.35, -0.1),
}


#: Where each via point puts the hand (``wrist``) or the held glass (``glass``): an offset from the
#: glass's table spot, or for ``drink`` from the mouth, torso frame, m.
TARGETS = {
    "pregrasp": (-0.07, 0.0, 0.09),
    "grasp": (-0.01, 0.0, 0.0),
    "lift": (-0.03, 0.0, 0.15),
    "drink": (0.015, 0.0, -0.01),
    "above": (0.0, 0.0, 0.08),
    "putdown": (0.0, 0.0, 0.012),
    "retreat": (-0.08, 0.0, 0.10),
}


@dataclass(frozen=True)
class Plan:
    """One episode's script: a posture target and an attachment wish per step."""

    targets: np.ndarray  # (steps, 11) joint-angle targets, rad
    desired: np.ndarray  # (steps,) bool
    segment: np.ndarray | None = None  # (steps,) index into SCRIPT of the segment each step is in


class _Kinematics:
    """Forward kinematics of the demonstrator on a private copy of the model."""

    def __init__(self) -> None:
        from dm_control import mjcf

        physics = mjcf.Physics.from_mjcf_model(M.build())
        self.m, self.d = physics.model.ptr, physics.data.ptr
        self._physics = physics  # keeps m and d alive
        ids = {
            "wrist": mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, "demo/r_wrist"),
            "mouth": mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, "demo/mouth"),
            "forearm": mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, "demo/r_forearm"),
        }
        self.ids = ids
        self.base = M.base_position("demo")

    def set(self, q: np.ndarray) -> None:
        self.d.qpos[: M.NJ] = q
        mujoco.mj_kinematics(self.m, self.d)

    def wrist(self) -> np.ndarray:
        return self.d.site_xpos[self.ids["wrist"]] - self.base

    def mouth(self) -> np.ndarray:
        return self.d.site_xpos[self.ids["mouth"]] - self.base

    def forearm(self) -> tuple[np.ndarray, np.ndarray]:
        f = self.ids["forearm"]
        return self.d.xpos[f] - self.base, self.d.xmat[f].reshape(3, 3).copy()

    def point(self, local: np.ndarray) -> np.ndarray:
        """A point fixed in the forearm frame, in the torso frame."""
        pos, rot = self.forearm()
        return pos + rot @ local


def _solve(kin, q0, point, target, weight_ref=0.02, axis=None, weight_axis=0.0):
    """Right-arm angles putting ``point`` (forearm frame) at ``target`` (torso frame)."""
    from scipy.optimize import least_squares  # 0.25 s to import; only when the IK is not cached

    lo, hi = (kin.m.jnt_range[3:7, i].copy() for i in (0, 1))
    q = q0.copy()

    def residual(x):
        q[ARM] = x
        kin.set(q)
        res = [kin.point(point) - target, weight_ref * (x - q0[ARM])]
        if axis is not None:
            res.append(weight_axis * (kin.forearm()[1][:, 2] - axis))
        return np.concatenate(res)

    sol = least_squares(residual, np.clip(q0[ARM], lo + 1e-6, hi - 1e-6), bounds=(lo, hi))
    q[ARM] = sol.x
    kin.set(q)
    err = np.linalg.norm(kin.point(point) - target)
    if err > 0.005:
        raise RuntimeError(f"inverse kinematics missed its target by {err:.3f} m")
    return q.copy()


@functools.cache
def via_points() -> dict[str, np.ndarray]:
    """The script's via points (11-vectors), as :func:`solve_via_points` finds them."""
    from .via_points import VIA_POINTS

    return {name: np.array(q) for name, q in VIA_POINTS.items()}


def solve_via_points() -> dict[str, np.ndarray]:
    """Solve the script's via points on the model (inverse kinematics, ~0.3 s)."""
    kin = _Kinematics()
    spot = np.array(M.GLASS_SPOT)
    wrist = np.array([0.0, 0.0, -M.FOREARM])  # the wrist site in the forearm frame
    q = {"start": M.START_POSTURE.copy()}

    def with_neck(base, name):
        out = base.copy()
        out[0:3] = _NECK[name]
        return out

    at = {name: np.array(offset) for name, offset in TARGETS.items()}
    q["pregrasp"] = _solve(kin, with_neck(q["start"], "pregrasp"), wrist, spot + at["pregrasp"])
    q["grasp"] = _solve(kin, with_neck(q["pregrasp"], "grasp"), wrist, spot + at["grasp"])
    # The glass centre in the forearm frame once grasped, and the forearm's direction then.
    kin.set(q["grasp"])
    pos, rot = kin.forearm()
    glass = rot.T @ (spot - pos)
    axis = rot[:, 2].copy()
    q["lift"] = _solve(kin, with_neck(q["grasp"], "lift"), glass, spot + at["lift"])
    drink = with_neck(q["lift"], "drink")
    kin.set(drink)
    q["drink"] = _solve(kin, drink, glass, kin.mouth() + at["drink"])
    upright = {"axis": axis, "weight_axis": 0.05}
    q["above"] = _solve(kin, with_neck(q["grasp"], "above"), glass, spot + at["above"], **upright)
    q["putdown"] = _solve(
        kin, with_neck(q["grasp"], "putdown"), glass, spot + at["putdown"], **upright
    )
    q["retreat"] = _solve(kin, with_neck(q["putdown"], "retreat"), wrist, spot + at["retreat"])
    return q


def _min_jerk(n: int) -> np.ndarray:
    s = np.arange(1, n + 1) / n
    return s**3 * (10 - 15 * s + 6 * s * s)


def plan(
    steps: int, rng: np.random.Generator, posture_noise: float = 0.0, timing_noise: float = 0.0
) -> Plan:
    """The postural targets for one episode of ``steps`` steps, with noise drawn from ``rng``."""
    points = via_points()
    names = sorted(set(n for n, _, _ in SCRIPT) - {"start"})
    noisy = dict(points)
    if posture_noise > 0:
        for name in names:
            noisy[name] = points[name] + rng.normal(0.0, posture_noise, M.NJ)
    durations = np.array([s for _, s, _ in SCRIPT], dtype=float)
    if timing_noise > 0:
        durations *= np.exp(timing_noise * rng.normal(size=len(durations)))
    edges = np.rint(np.concatenate([[0], np.cumsum(durations)]) / durations.sum() * steps)
    edges = edges.astype(int)
    targets = np.empty((steps, M.NJ))
    desired = np.zeros(steps, dtype=bool)
    segment = np.zeros(steps, dtype=np.int8)
    previous = noisy["start"]
    for k, ((name, _, want), a, b) in enumerate(zip(SCRIPT, edges[:-1], edges[1:], strict=True)):
        goal = noisy[name]
        if b > a:
            targets[a:b] = previous + np.outer(_min_jerk(b - a), goal - previous)
            desired[a:b] = want
            segment[a:b] = k
        previous = goal
    return Plan(targets=targets, desired=desired, segment=segment)


def write_via_points(path: Path | None = None) -> Path:
    """Solve the via points and write them as the module :mod:`.via_points` (exact floats)."""
    path = Path(path or Path(__file__).with_name("via_points.py"))
    source = path.read_text() if path.exists() else '"""Via points."""\n\n# fmt: off'
    body = ["# fmt: off", "VIA_POINTS: dict[str, tuple[float, ...]] = {"]
    for name, q in solve_via_points().items():
        values = [repr(float(x)) for x in q]
        body.append(f"    {name!r}: (")
        body += ["        " + ", ".join(values[i : i + 3]) + "," for i in range(0, len(values), 3)]
        body.append("    ),")
    body += ["}", "# fmt: on"]
    path.write_text(source[: source.index("# fmt: off")] + "\n".join(body) + "\n")
    return path


if __name__ == "__main__":  # pragma: no cover
    print(f"wrote {write_via_points()}")
