"""The demonstrator's via points, as :func:`.demonstrator.solve_via_points` finds them.

Solving them takes ~0.3 s (scipy's least squares on the model, and importing scipy) in every
process that builds a humanoid world, i.e. in every worker of a sweep; the values are the same
every time, so they are kept here. ``tests/humanoid/test_humanoid_demonstrator.py`` solves them
again and compares; after a change to the model or the script, regenerate this file with
``python -m _mirrorsim_plugins.humanoid.demonstrator``.
"""

# fmt: off
VIA_POINTS: dict[str, tuple[float, ...]] = {
    'start': (
        0.0, 0.1, 0.0,
        0.1, 0.0, 0.0,
        1.5, 0.1, 0.0,
        0.0, 1.5,
    ),
    'pregrasp': (
        0.0, 0.45, -0.1,
        -0.03291251130857992, 0.11896131229225096, 0.1216673360562187,
        1.5557680969172207, 0.1, 0.0,
        0.0, 1.5,
    ),
    'grasp': (
        0.0, 0.5, -0.15,
        -0.04867817260830019, 0.37002519487052105, 0.11498516814073295,
        0.8949101196485553, 0.1, 0.0,
        0.0, 1.5,
    ),
    'lift': (
        0.0, 0.3, -0.1,
        -0.041772958326627266, 0.263224177548148, 0.12254194017850353,
        1.5938820458066123, 0.1, 0.0,
        0.0, 1.5,
    ),
    'drink': (
        0.0, -0.2, 0.0,
        0.48132029984035213, 1.731581081267683, 0.4880361768289253,
        2.1226758605314195, 0.1, 0.0,
        0.0, 1.5,
    ),
    'above': (
        0.0, 0.45, -0.1,
        -0.0447609723742845, 0.33168229560011586, 0.11469978339377404,
        1.2337765168884751, 0.1, 0.0,
        0.0, 1.5,
    ),
    'putdown': (
        0.0, 0.5, -0.15,
        -0.04723639941512364, 0.3580317525503905, 0.11476450974041642,
        0.9549884851858165, 0.1, 0.0,
        0.0, 1.5,
    ),
    'retreat': (
        0.0, 0.35, -0.1,
        -0.027096320057341357, 0.09388255520681084, 0.129876700903637,
        1.6202708658045046, 0.1, 0.0,
        0.0, 1.5,
    ),
}
# fmt: on
