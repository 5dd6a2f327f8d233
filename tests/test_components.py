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
    p = MinMaxPerception(MinMaxConfig(name="minmax", noise=0.0, min_span=1e-3), dim=3)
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

    from mirrorsim.figures import network_figure

    rng = np.random.default_rng(0)
    spread = rng.uniform(-1, 1, size=(20, 5))
    crowded = np.vstack([spread, 0.01 * rng.standard_normal((12, 5))])
    edges = np.array([[i, i + 1] for i in range(len(crowded) - 1)])
    wide = matplotlib.image.imread(network_figure(tmp_path / "c.png", crowded, edges)).shape[1]
    plain = matplotlib.image.imread(network_figure(tmp_path / "s.png", spread, edges[:19])).shape[1]
    assert wide > 1.5 * plain  # the crowded network got a second, close-up panel
