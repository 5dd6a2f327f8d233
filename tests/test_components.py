"""The built-in perception and the attention plug-in's config."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest
from _mirrorsim_plugins.attention_gwr import GWRConfig, build
from _mirrorsim_plugins.perception import MinMaxConfig, MinMaxPerception

from mirrorsim.errors import StimulusError
from mirrorsim.gwr import GrowWhenRequired


def test_gwr_config_defaults_are_the_networks_own():
    params = inspect.signature(GrowWhenRequired).parameters
    for f in dataclasses.fields(GWRConfig):
        if f.name != "name":
            assert f.default == params[f.name].default, f.name
    net = build(GWRConfig(name="gwr", novelty=0.7), dim=5, seed=3)
    assert net.novelty == 0.7 and net.dim == 5


def test_minmax_maps_the_recording_onto_the_unit_cube_and_back():
    rng = np.random.default_rng(0)
    data = rng.uniform([-5, 0, 10], [5, 1, 10.0001], size=(500, 3))
    p = MinMaxPerception(
        MinMaxConfig(name="minmax", noise=0.0, min_span=1e-3, scale="dimension"), dim=3
    )
    p.fit(data)
    x = p(data, rng)
    assert np.allclose(x[:, :2].min(axis=0), 0) and np.allclose(x[:, :2].max(axis=0), 1)
    assert x[:, 2].max() <= 0.1 + 1e-9  # a dimension that barely moved is not blown up
    assert np.allclose(p.to_world(x), data)


def test_minmax_noise_comes_from_the_generator_only():
    p = MinMaxPerception(MinMaxConfig(name="minmax", noise=0.05), dim=2)
    p.fit(np.array([[0.0, 0.0], [1.0, 2.0]]))
    a = p(np.array([0.5, 1.0]), np.random.default_rng(7))
    b = p(np.array([0.5, 1.0]), np.random.default_rng(7))
    c = p(np.array([0.5, 1.0]), np.random.default_rng(8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.allclose(a, [0.5, 0.5], atol=0.3)


@pytest.mark.parametrize(
    ("stimulus", "match"),
    [([np.nan, 0.0], "NaN"), ([np.inf, 0.0], "inf"), ([0.0, 0.0, 0.0], "3 dimensions")],
)
def test_minmax_refuses_bad_stimuli(stimulus, match):
    p = MinMaxPerception(MinMaxConfig(name="minmax"), dim=2)
    with pytest.raises(StimulusError, match=match):
        p(np.array(stimulus), np.random.default_rng(0))


def test_shared_range_checks_name_the_field():
    from dataclasses import dataclass

    from mirrorsim.config import require_at_least, require_choice, require_positive
    from mirrorsim.errors import ConfigError

    @dataclass
    class C:
        a: float = 1.0
        b: int = 3
        mode: str = "x"

    require_positive(C(), "a")
    require_at_least(C(), 3, "b")
    with pytest.raises(ConfigError, match="^a must be positive, got -1"):
        require_positive(C(a=-1), "a")
    with pytest.raises(ConfigError, match="^b must be at least 4, got 3"):
        require_at_least(C(), 4, "b")
    with pytest.raises(ConfigError, match="^mode must be one of x, y, got 'z'"):
        require_choice(C(mode="z"), "mode", ("x", "y"))


def test_network_figure_adds_a_close_up_only_when_nodes_crowd(tmp_path):
    import matplotlib.image

    from mirrorsim.outputs.figures import network_figure

    rng = np.random.default_rng(0)
    spread = rng.uniform(-1, 1, size=(20, 5))
    crowded = np.vstack([spread, 0.01 * rng.standard_normal((12, 5))])
    edges = np.array([[i, i + 1] for i in range(len(crowded) - 1)])
    wide = matplotlib.image.imread(network_figure(tmp_path / "c.png", crowded, edges)).shape[1]
    plain = matplotlib.image.imread(network_figure(tmp_path / "s.png", spread, edges[:19])).shape[1]
    assert wide > 1.5 * plain  # the crowded network got a second, close-up panel


def _fitted(config: MinMaxConfig, data: np.ndarray, layout) -> MinMaxPerception:
    p = MinMaxPerception(config, dim=data.shape[1])
    p.use_layout(layout)
    p.fit(data)
    return p


def test_minmax_scales_one_span_per_quantity_when_asked():
    rng = np.random.default_rng(1)
    # quantity "a": a wide dimension and one that moved only by noise; "b": one of its own
    data = np.column_stack(
        [rng.uniform(0, 4, 400), rng.normal(2, 0.01, 400), rng.uniform(-1, 1, 400)]
    )
    layout = {"a": slice(0, 2), "b": [2]}
    per_dim = _fitted(MinMaxConfig(name="minmax", noise=0.0, scale="dimension"), data, layout)
    per_quantity = _fitted(MinMaxConfig(name="minmax", noise=0.0, scale="quantity"), data, layout)
    assert np.array_equal(per_dim.lo, per_quantity.lo)  # each dimension keeps its own offset
    assert per_quantity.span[0] == per_quantity.span[1] == per_dim.span[0]
    assert per_quantity.span[2] == per_dim.span[2]
    x = per_quantity(data, rng)
    assert x[:, 1].max() < 0.02  # the noise-only dimension is not stretched to [0, 1]
    assert np.isclose(per_dim(data, rng)[:, 1].max(), 1.0)
    assert np.allclose(per_quantity.to_world(x), data)


def test_minmax_span_floor_is_a_fraction_of_its_quantitys_largest_span():
    rng = np.random.default_rng(2)
    data = np.column_stack([rng.uniform(0, 10, 300), rng.normal(0, 0.01, 300)])
    floored = _fitted(
        MinMaxConfig(name="minmax", scale="dimension", span_floor=0.2), data, {"q": slice(0, 2)}
    )
    plain = _fitted(MinMaxConfig(name="minmax", scale="dimension"), data, {"q": slice(0, 2)})
    assert floored.span[0] == plain.span[0]
    assert floored.span[1] == pytest.approx(0.2 * plain.span[0])
    # a dimension outside every named quantity is a quantity of its own: no floor from others
    alone = _fitted(
        MinMaxConfig(name="minmax", scale="dimension", span_floor=0.2), data, {"q": [0]}
    )
    assert alone.span[1] == plain.span[1]


@pytest.mark.parametrize(
    ("option", "match"), [({"scale": "global"}, "scale"), ({"span_floor": 1.5}, "span_floor")]
)
def test_minmax_refuses_a_bad_scaling_option(option, match):
    from mirrorsim.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        MinMaxConfig(name="minmax", **option)


def test_the_worlds_layout_reaches_the_perception():
    from mirrorsim.application import execute as app

    reg = app.registry()  # first: the plug-ins bring their config groups
    run = app.build_run(app.compose(["+world=humanoid", "perception.scale=quantity"]), reg)
    try:
        q = run.perception.quantity
        assert len(set(q[0:11].tolist())) == 1 and q[0] != q[11]  # angles one, velocities another
        assert len(set(q.tolist())) == 6
    finally:
        run.world.close()
