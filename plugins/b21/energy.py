"""The evaluation: "energy" the robot acquires from the wall at particular orientations from it.

Definition (computed from the robot's *true* pose and the known arena geometry, not from the noisy
sonar). A recall step earns **one unit** when, after the step, some wall of the square arena has

* its distance from the robot's rim (centre-to-wall distance minus ``robot_radius``) within
  ``[energy_band_min, energy_band_max]`` (default 0.10 .. 0.60 m), and
* the robot's heading within ``energy_angle_deg`` (default 20 deg) of parallel to that wall, in
  either direction of travel (so the wall is on the robot's left or right side).

An episode's **energy** is the sum of its units minus ``avoidance_penalty`` (default 10 units, about
2.4 s of good wall following) per obstacle-avoidance trigger; a trigger is an onset (the step the
avoidance takes over), not a step under avoidance. Interrupt steps earn energy like any other (the
robot turning away rarely does). :func:`evaluate` reports the mean over recall episodes of

* ``energy``: units minus penalty; ``energy_raw``: units;
* ``avoidance_triggers``: onsets per episode; ``interrupts``: interrupts per episode;
* ``energy_steps_fraction``: the fraction of steps outside interrupts that earned a unit.

A step's unit is written once, compiled (:func:`step_energy`): the world's Python step and the
compiled recall loop (``fused.py``) both call it.
"""

from __future__ import annotations

import math

import numpy as np

from mirrorsim.compiled import njit


@njit()
def step_energy(x, y, heading, size, radius, band_min, band_max, max_angle):  # pragma: no cover
    """1.0 if the pose earns energy (module docstring), else 0.0; ``max_angle`` in radians."""
    h = heading % math.pi  # the heading's line, in [0, pi)
    off_horizontal = min(h, math.pi - h)  # from the bottom and top walls' direction
    off_vertical = abs(h - math.pi / 2)  # from the left and right walls' direction
    if band_min <= y - radius <= band_max and off_horizontal <= max_angle:
        return 1.0
    if band_min <= size - y - radius <= band_max and off_horizontal <= max_angle:
        return 1.0
    if band_min <= x - radius <= band_max and off_vertical <= max_angle:
        return 1.0
    if band_min <= size - x - radius <= band_max and off_vertical <= max_angle:
        return 1.0
    return 0.0


def pose_energy(x, y, heading, size, radius, band_min, band_max, max_angle) -> np.ndarray:
    """:func:`step_energy` for arrays of poses."""
    x, y, heading = (np.asarray(a, dtype=float) for a in (x, y, heading))
    h = np.mod(heading, np.pi)
    off_h = np.minimum(h, np.pi - h)
    off_v = np.abs(h - np.pi / 2)
    earned = np.zeros(np.broadcast(x, y, h).shape, dtype=bool)
    for d, off in ((y - radius, off_h), (size - y - radius, off_h), (x - radius, off_v)):
        earned |= (d >= band_min) & (d <= band_max) & (off <= max_angle)
    d = size - x - radius
    earned |= (d >= band_min) & (d <= band_max) & (off_v <= max_angle)
    return earned.astype(float)


def evaluate(traces: list[dict[str, np.ndarray]], penalty: float) -> dict[str, float]:
    """The world's measures from one dict of stacked per-step traces per recall episode."""
    if not traces:
        raise ValueError("measure needs at least one recall episode's trace")
    energy, raw, triggers, fraction, interrupts = [], [], [], [], []
    for tr in traces:
        units = np.asarray(tr["energy"], dtype=float)
        onsets = float(np.sum(tr["avoidance_onset"]))
        inside = np.asarray(tr["interrupt"], dtype=bool)
        outside = ~inside
        raw.append(float(units.sum()))
        triggers.append(onsets)
        energy.append(raw[-1] - penalty * onsets)
        fraction.append(float(units[outside].mean()) if outside.any() else 0.0)
        interrupts.append(float(np.sum(tr["interrupt_onset"])))
    return {
        "energy": float(np.mean(energy)),
        "energy_raw": float(np.mean(raw)),
        "avoidance_triggers": float(np.mean(triggers)),
        "energy_steps_fraction": float(np.mean(fraction)),
        "interrupts": float(np.mean(interrupts)),
    }
