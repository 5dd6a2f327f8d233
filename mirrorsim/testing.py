"""Conformance checks for plug-in authors, in the spirit of Gymnasium's ``check_env``.

Call them from your own tests::

    from mirrorsim.testing import check_plugin
    import my_plugin

    def test_my_plugin_keeps_the_contract():
        check_plugin(my_plugin)

Each check raises :class:`ContractError` (an ``AssertionError``) with one sentence naming the broken
rule: shapes and dtypes, finiteness, determinism for a seed, the node-schema bookkeeping.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pluggy

from mirrorsim import hookspecs
from mirrorsim.components import NodeListener
from mirrorsim.controls import BUILTIN as BUILTIN_CONTROLS
from mirrorsim.controls import WORLD_CONSTANTS
from mirrorsim.plugins import KINDS
from mirrorsim.world import PHASES, Observation, World


class ContractError(AssertionError):
    """A component does not keep its hook contract."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ContractError(message)


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def _check_observation(world: World, obs: Any, where: str) -> None:
    _require(isinstance(obs, Observation), f"{where}: observe() must return an Observation")
    s = np.asarray(obs.stimulus)
    _require(
        s.shape == (world.stimulus_dim,),
        f"{where}: stimulus has shape {s.shape}, expected ({world.stimulus_dim},)",
    )
    _require(np.issubdtype(s.dtype, np.floating), f"{where}: stimulus must be floating point")
    _require(bool(np.isfinite(s).all()), f"{where}: stimulus holds NaN or inf")
    _require(isinstance(obs.in_context, bool | np.bool_), f"{where}: in_context must be a bool")


def rollout(
    world: World | type[World],
    phase: str,
    steps: int,
    seed: int = 0,
    controller: Any = None,
    episode: int = 0,
    trace: bool = True,
    check: bool = False,
    config: Any = None,
) -> dict[str, np.ndarray]:
    """Step one live episode of ``world`` in the scheduler's order, without a learner.

    Each step: observe; the demonstrator acts (if the phase has one); the learner's body is driven
    by ``controller`` (default: the world's innate behaviour, e.g. the B21 following the human);
    ``before_step``, ``step``, ``after_step``; then ``trace()`` if ``trace``. Generators: the world
    gets ``seed``, the demonstrator ``seed + 1``, the controller ``seed + 2``.

    Args:
        world: a world, or a :class:`~mirrorsim.world.World` subclass: it is then built from
            ``config`` (an instance of its config dataclass; left out: the defaults of the
            dataclass it is registered with), and closed again at the end.
        config: a world class's config; only with a class.

    Returns:
        The stacked ``trace()`` values (if traced), plus ``stimulus`` (T, stimulus_dim) and
        ``in_context`` (T,), what the learner perceived at each step.

    Raises:
        TypeError: ``world`` is neither a world nor a world class (one line saying what is).
    """
    if isinstance(world, type):
        built = _build_world(world, config)
        try:
            return rollout(built, phase, steps, seed, controller, episode, trace, check)
        finally:
            built.close()
    if not isinstance(world, World):
        raise TypeError(
            f"rollout takes a mirrorsim.world.World or a World subclass, not "
            f"{type(world).__name__}: e.g. rollout(MyWorld, 'record', 100, config=MyConfig())"
        )
    if config is not None:
        raise TypeError(
            f"rollout was given a built {type(world).__name__} and a config: pass the config "
            f"with the class, rollout({type(world).__name__}, ..., config=...), or the world alone"
        )
    world.initialize_episode(phase, episode, _rng(seed))
    demo = world.demonstrator(phase)
    learner = controller or world.innate_behaviour(phase)
    demo_rng, learner_rng = _rng(seed + 1), _rng(seed + 2)
    stimuli = np.empty((steps, world.stimulus_dim))
    context = np.empty(steps, dtype=bool)
    rows = []
    for step in range(steps):
        obs = world.observe()
        if check:
            _check_observation(world, obs, f"{world.name} {phase} step {step}")
        stimuli[step] = obs.stimulus
        context[step] = obs.in_context
        if demo is not None:
            world.act_demonstrator(demo(obs, demo_rng))
        if learner is not None:
            world.act_learner(learner(obs, learner_rng))
        world.before_step()
        world.step()
        world.after_step()
        if trace:
            rows.append(world.trace())
    out = {key: np.asarray([row[key] for row in rows]) for key in rows[0]} if rows else {}
    out["stimulus"] = stimuli
    out["in_context"] = context
    return out


def _build_world(cls: type, config: Any) -> World:
    """``cls(config)``; without ``config``, the defaults of the config it is registered with."""
    if not issubclass(cls, World):
        raise TypeError(
            f"rollout takes a mirrorsim.world.World or a World subclass, not the class "
            f"{cls.__name__}"
        )
    if config is None:
        from mirrorsim.application.assembly import (
            registry,  # imports Hydra: only for a class's defaults
        )
        from mirrorsim.errors import MirrorsimError

        try:
            registered = registry(announce=False).get("world", cls.name)
        except MirrorsimError:
            registered = None
        if registered is None or registered.factory is not cls:
            raise TypeError(
                f"rollout({cls.__name__}, ...) needs its config: {cls.__name__} is not a "
                f"registered world, so pass one, e.g. rollout({cls.__name__}, 'record', 100, "
                f"config=MyConfig())"
            )
        config = registered.config(name=cls.name)
    return cls(config)


def check_world(world: World, steps: int = 50, seed: int = 0) -> None:
    """A world observes, steps, traces and measures by the contract, and is deterministic."""
    _require(isinstance(world, World), "a world must subclass mirrorsim.world.World")
    _require(bool(world.name), "a world must set its class attribute 'name'")
    _require(world.stimulus_dim > 0, "a world must set a positive 'stimulus_dim'")
    _require(bool(world.default_inverse_model), "a world must name its 'default_inverse_model'")
    _require(world.demonstrator("record") is not None, "a world needs a demonstrator to record")
    for phase in PHASES:
        if phase == "learn":
            continue  # learning replays the recording: no physics
        first = rollout(world, phase, steps, seed, trace=False, check=True)["stimulus"]
        again = rollout(world, phase, steps, seed, trace=False)["stimulus"]
        _require(
            np.array_equal(first, again),
            f"{world.name}: the {phase} phase is not deterministic for a seed",
        )
    world.initialize_episode("recall", 0, _rng(seed))
    rows = []
    for _ in range(steps):
        world.observe()
        world.act_learner(None)
        world.step()
        row = world.trace()
        _require(isinstance(row, dict), f"{world.name}: trace() must return a dict")
        rows.append(row)
    own = world.self_stimulus()  # optional: the learner's own state, as it sees the demonstrator
    if own is not None:
        shape = np.shape(own)
        _require(
            shape == (world.stimulus_dim,) and bool(np.isfinite(own).all()),
            f"{world.name}: self_stimulus() must be a finite vector of stimulus_dim "
            f"({world.stimulus_dim}), got shape {shape}",
        )
    keys = set(rows[0])
    _require(all(set(r) == keys for r in rows), f"{world.name}: trace() keys change between steps")
    trace = {k: np.asarray([r[k] for r in rows]) for k in keys}
    trace["winner"] = np.full(steps, -1)
    measures = world.measure([trace])
    _require(isinstance(measures, dict) and measures, f"{world.name}: measure() must return a dict")
    for key, value in measures.items():
        _require(
            isinstance(value, int | float | np.number) and np.isfinite(value),
            f"{world.name}: measure {key!r} must be a finite number, got {value!r}",
        )
    for name, controller in world.baselines().items():
        _require(callable(controller), f"{world.name}: baseline {name!r} is not callable")
        rollout(world, "recall", min(steps, 10), seed, controller, check=True)
    for key in world.headline_measures:
        _require(key in measures, f"{world.name}: headline measure {key!r} is not measured")
    for key, _ in world.pair_ranking:
        _require(key in measures, f"{world.name}: pair_ranking measure {key!r} is not measured")
    for name in world.constant_controls:
        _require(
            name not in BUILTIN_CONTROLS and name != WORLD_CONSTANTS,
            f"{world.name}: constant control {name!r} has the name of a built-in control",
        )
        target = np.asarray(world.constant_target(name), dtype=float)
        _require(
            target.shape == (world.stimulus_dim,) and np.isfinite(target).all(),
            f"{world.name}: constant_target({name!r}) must be a finite vector of "
            f"stimulus_dim ({world.stimulus_dim}) values, got shape {target.shape}",
        )


def check_perception(perception: Any, dim: int, seed: int = 0) -> None:
    """Fit, scale with seeded noise, and map back to world units by the contract."""
    data = _rng(seed).uniform(-2, 3, size=(200, dim))
    perception.fit(data)
    x1 = perception(data[0], _rng(seed))
    x2 = perception(data[0], _rng(seed))
    _require(np.shape(x1) == (dim,), f"perception returned shape {np.shape(x1)}, expected ({dim},)")
    _require(np.array_equal(x1, x2), "perception is not deterministic for a generator state")
    batch = perception(data[:5], _rng(seed))
    _require(np.shape(batch) == (5, dim), "perception must accept a (T, dim) batch")
    back = perception.to_world(np.asarray(x1))
    _require(np.shape(back) == (dim,), "to_world must keep the vector's shape")
    _require(bool(np.isfinite(back).all()), "to_world returned NaN or inf")


class _Ledger(NodeListener):
    def __init__(self) -> None:
        self.nodes: dict[int, np.ndarray] = {}

    def node_added(self, node_id, weight, x):
        _require(node_id not in self.nodes, f"node id {node_id} was added twice")
        self.nodes[node_id] = np.array(weight)

    def node_updated(self, node_id, weight, x, rate):
        _require(node_id in self.nodes, f"node id {node_id} was updated before it was added")
        self.nodes[node_id] = np.array(weight)

    def node_removed(self, node_id):
        _require(node_id in self.nodes, f"node id {node_id} was removed but never added")
        del self.nodes[node_id]


def check_attention(factory: Any, dim: int, seed: int = 0, steps: int = 300) -> None:
    """``factory(dim=, seed=)`` builds a network whose events match its nodes, deterministically."""
    stream = _rng(seed).uniform(0, 1, size=(steps, dim))

    def run() -> Any:
        net = factory(dim=dim, seed=seed)
        ledger = _Ledger()
        net.listener = ledger
        for i, x in enumerate(stream):
            w = net.learn(x)
            _require(0 <= w < len(net), f"learn() returned {w}, not a node index (step {i})")
            _require(
                set(ledger.nodes) == {int(n) for n in net.node_ids},
                f"node events disagree with node_ids after step {i}",
            )
        return net

    net, again = run(), run()
    _require(
        np.array_equal(net.weights, again.weights), "the network is not deterministic for a seed"
    )
    if callable(getattr(net, "learn_sequence", None)):
        # the learning phase calls learn_sequence when a network has it: it must be learn, faster
        fast = factory(dim=dim, seed=seed)
        ledger = _Ledger()
        fast.listener = ledger
        winners = np.asarray(fast.learn_sequence(stream))
        _require(winners.shape == (steps,), f"learn_sequence returned shape {winners.shape}")
        _require(
            np.array_equal(fast.weights, net.weights)
            and np.array_equal(np.asarray(fast.node_ids), np.asarray(net.node_ids)),
            "learn_sequence(stimuli) gives another network than learn() on each row",
        )
        _require(
            set(ledger.nodes) == {int(n) for n in fast.node_ids},
            "learn_sequence's node events disagree with node_ids",
        )
    before = np.array(net.weights)
    r = net.recognise(stream[0])
    _require(-1 <= r < len(net), f"recognise() returned {r}")
    _require(np.array_equal(before, net.weights), "recognise() changed the network")


def check_schema_update(schema_update: Any, dim: int, seed: int = 0) -> None:
    """Schemas are made from a node, updated with stimuli, and give targets of the node's shape."""
    rng = _rng(seed)
    w = rng.uniform(size=dim)
    schema = schema_update.create(w.copy(), w.copy())
    for _ in range(20):
        schema = schema_update.update(schema, w, rng.uniform(size=dim), 0.1)
    # the optional parts (docs/plugins.md): told each learning stimulus, reading the perception
    observed = getattr(schema_update, "observed", None)
    if observed is not None:
        begin = getattr(schema_update, "begin_sequence", None)
        if begin is not None:
            begin()
        for _ in range(200):
            observed(schema, rng.uniform(size=dim))
    reads = bool(getattr(schema_update, "reads_perception", False))
    for step in (0, 1, 100):
        targets = [schema_update.target(schema, step, w)]
        if reads:
            targets.append(schema_update.target(schema, step, w, rng.uniform(size=dim)))
        for target in targets:
            t = np.asarray(target)
            _require(t.shape == (dim,), f"schema target has shape {t.shape}, expected ({dim},)")
            _require(bool(np.isfinite(t).all()), "schema target holds NaN or inf")


def check_inverse_model(inverse_model: Any, world: World, seed: int = 0, steps: int = 20) -> None:
    """The inverse model commands the world from a target and from ``None`` (no node)."""
    world.initialize_episode("recall", 0, _rng(seed))
    inverse_model.reset(_rng(seed))
    for step in range(steps):
        obs = world.observe()
        target = None if step % 2 else np.asarray(obs.stimulus, dtype=float)
        world.act_learner(inverse_model.command(target, obs))
        world.step()


def check_compiled_recall(run: Any, controls: tuple[str, ...] = ("shuffled",)) -> None:
    """A world's compiled recall loop (:meth:`~mirrorsim.world.World.compiled_recall_episode`)
    gives the Python step loop's traces bit for bit.

    ``run`` is a learnt :class:`~mirrorsim.engine.scheduler.Run` (``run.learn(run.record())``) of
    the components the loop stands in for. Its recall, and each of ``controls``', is made both ways;
    every trace array must be equal, dtype and shape included, and the compiled loop must have
    run (not answered None) for at least one of them.
    """
    world = run.world
    used: list[bool] = []
    original = world.compiled_recall_episode

    def spy(*args: Any) -> Any:
        out = original(*args)
        used.append(out is not None)
        return out

    before = run.compiled_recall
    world.compiled_recall_episode = spy  # the instance's attribute: only this check sees it
    results = {}
    try:
        for compiled in (False, True):
            run.compiled_recall = compiled
            recalls = [("mirror", run.recall())]
            recalls += [(n, run.recall(run.control_recaller(n), n)) for n in controls]
            results[compiled] = recalls
    finally:
        del world.compiled_recall_episode
        run.compiled_recall = before
    _require(
        any(used),
        f"{world.name}: compiled_recall_episode answered None for every recall: it has no "
        "compiled loop for these components",
    )
    for (name, python), (_, compiled) in zip(results[False], results[True], strict=True):
        for episode, (a, b) in enumerate(zip(python, compiled, strict=True)):
            _require(
                set(a) == set(b),
                f"{world.name}: the compiled {name} recall's trace keys differ from the Python "
                f"loop's: {sorted(set(a) ^ set(b))}",
            )
            for key in a:
                x, y = np.asarray(a[key]), np.asarray(b[key])
                # bit for bit: a NaN (the B21's absent human) equals itself, -0.0 is not 0.0
                same = x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
                _require(
                    same,
                    f"{world.name}: the compiled {name} recall's {key!r} (episode {episode}) is "
                    "not the Python loop's bit for bit",
                )


def check_plugin(plugin: Any, seed: int = 0) -> None:
    """Register ``plugin`` alone and run the matching check on every component it registers."""
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    pm.register(plugin)
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        raise ContractError(f"the plug-in declares a hook mirrorsim does not have: {exc}") from None
    found: dict[str, dict[str, tuple[Any, type | None]]] = {k: {} for k in KINDS}
    for kind, hook in KINDS.items():
        for impl in getattr(pm.hook, hook).get_hookimpls():
            impl.function(
                register=lambda n, f, config=None, k=kind: found[k].__setitem__(n, (f, config))
            )
    worlds = {}
    for name, (factory, config) in found["world"].items():
        world = factory(config(name=name) if config else None)
        check_world(world, seed=seed)
        worlds[name] = world
    for name, (factory, config) in found["perception"].items():
        check_perception(factory(config(name=name) if config else None, dim=4), 4, seed)
    for name, (factory, config) in found["attention"].items():
        cfg = config(name=name) if config else None
        check_attention(lambda dim, seed, f=factory, c=cfg: f(c, dim=dim, seed=seed), 4, seed)
    for name, (factory, config) in found["schema"].items():
        check_schema_update(factory(config(name=name) if config else None), 4, seed)
    for name, (factory, config) in found["inverse_model"].items():
        for world in worlds.values():
            if world.default_inverse_model == name:
                check_inverse_model(factory(config(name=name) if config else None, world), world)
