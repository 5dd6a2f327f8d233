"""The two cloned learners, scikit-learn's models (:func:`estimator`), kept as the arrays they
predict with.

``bc_knn``: a k-nearest-neighbour (``KNeighborsClassifier`` / ``KNeighborsRegressor``, uniform
weights, Euclidean); ``bc_mlp``: a multilayer perceptron of one hidden layer of rectified units
(``MLPClassifier`` / ``MLPRegressor``, Adam), seeded from the run's seed. A classifier chooses one
of the learner's own commands (the B21's), a regressor a target vector (the humanoid's). Each
prediction is :mod:`.predict`'s compiled function on the fitted arrays; only the MLP's fit needs
scikit-learn (the kNN's arrays are its training steps).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from mirrorsim.controls.nearest.index import Index

from . import predict as _predict


@dataclass(eq=False)
class Learner:
    """A fitted learner as its prediction reads it.

    Attributes:
        kind: ``knn`` or ``mlp``.
        arrays: ``knn``: the training inputs ``(N, dim)`` and their labels (class indices,
            ``(N,)`` int64) or targets ``(N, out)`` (given), then their search index (made
            here: :class:`~mirrorsim.controls.nearest.index.Index`' blocks of projected rows,
            chunk centres and radii, mean and axes); ``mlp``: its weights and biases, input to
            hidden then hidden to output.
        classes: the number of classes of a classifier; 0 for a regressor.
        k: the neighbours a ``knn`` asks.
        scratch: what a prediction writes: ``knn``: the neighbours' squared distances and rows
            (the last prediction's), the perception's projection, each chunk's lower bound and
            the chunks searched; ``mlp``: the hidden layer and the output.
        counts: a ``knn`` classifier's votes of each class.
        warm: a ``knn``'s ``scratch`` holds the last prediction's neighbours, whose rows bound
            the next search (the same answer, found sooner). A compiled recall loop predicts
            with these very arrays and hands :attr:`warm` back
            (:meth:`~.drivers.ClonedCommands.resume`).
    """

    kind: str
    arrays: tuple
    classes: int
    k: int = 1

    def __post_init__(self) -> None:
        self.arrays = tuple(np.ascontiguousarray(a) for a in self.arrays)
        if self.kind == "knn":
            if len(self.arrays) == 2:  # (the inputs and outputs: the index is made once)
                index = Index(self.arrays[0])
                found = (index.blocks, index.centres, index.radii, index.mean, index.axes)
                self.arrays = (*self.arrays, *(np.ascontiguousarray(a) for a in found))
            chunks = self.arrays[3].shape[1]
            self.scratch = (
                np.empty(self.k),
                np.empty(self.k, dtype=np.int64),
                np.empty(self.arrays[6].shape[1]),
                np.empty(chunks),
                np.empty(chunks, dtype=np.int64),
            )
        else:
            self.scratch = (np.empty(self.arrays[0].shape[1]), np.empty(self.arrays[2].shape[1]))
        self.counts = np.zeros(max(self.classes, 1), dtype=np.int64)
        self.warm = False

    @property
    def out_dim(self) -> int:
        """The length of a regressor's prediction."""
        return int(self.arrays[1].shape[1] if self.kind == "knn" else self.arrays[2].shape[1])

    def predict_class(self, x: np.ndarray) -> int:
        """The class index ``x`` is given (a classifier)."""
        x = np.ascontiguousarray(x, dtype=float)
        a, scratch = self.arrays, self.scratch
        if self.kind == "knn":
            c = _predict.knn_class(a, self.classes, x, scratch, self.counts, self.warm)
            self.warm = True
            return int(c)
        return int(_predict.mlp_class(a[0], a[1], a[2], a[3], x, *scratch))

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The target vector ``x`` is given (a regressor), a new array."""
        x = np.ascontiguousarray(x, dtype=float)
        a, scratch = self.arrays, self.scratch
        out = np.empty(self.out_dim)
        if self.kind == "knn":
            _predict.knn_mean(a, x, scratch, out, self.warm)
            self.warm = True
        else:
            _predict.mlp_output(a[0], a[1], a[2], a[3], x, scratch[0], out)
        return out


def estimator(kind: str, classify: bool, k: int, hidden: int, epochs: int, seed: int):
    """Learner ``kind``'s scikit-learn model, not fitted: what each learner is, written once.

    ``knn``: ``KNeighborsClassifier`` / ``KNeighborsRegressor`` of ``k`` neighbours (uniform
    weights, Euclidean); ``mlp``: ``MLPClassifier`` / ``MLPRegressor`` of one hidden layer of
    ``hidden`` rectified units, Adam for at most ``epochs`` passes, ``random_state=seed``.
    Imports scikit-learn (~1.5 s, scipy.stats with it): only an ``mlp`` fit needs it.
    """
    if kind == "knn":
        from sklearn.neighbors import KNeighborsClassifier, KNeighborsRegressor

        return (KNeighborsClassifier if classify else KNeighborsRegressor)(n_neighbors=k)
    from sklearn.neural_network import MLPClassifier, MLPRegressor

    options = dict(hidden_layer_sizes=(hidden,), max_iter=epochs, random_state=seed)
    return (MLPClassifier if classify else MLPRegressor)(**options)


def fit(
    kind: str,
    inputs: np.ndarray,
    outputs: np.ndarray,
    classify: bool,
    k: int,
    hidden: int,
    epochs: int,
    seed: int,
) -> Learner:
    """Learner ``kind`` (``knn``, ``mlp``: :func:`estimator`'s models) fitted on
    ``inputs -> outputs``.

    A ``knn``'s fit is its training steps as they are, what scikit-learn's ``fit`` keeps (its
    prediction is :mod:`.predict`'s, on them): no scikit-learn is imported for it. An ``mlp``
    is fitted by scikit-learn and kept as its weights.

    Args:
        inputs: ``(N, dim)``, what the learner perceived.
        outputs: ``(N,)`` class indices (``classify``) or ``(N, out)`` targets.
        k: the neighbours of ``knn`` (at most ``N``).
        hidden: the hidden units of ``mlp``.
        epochs: the most passes of ``mlp``'s Adam over the data.
        seed: ``mlp``'s ``random_state`` (its initial weights and its batches).
    """
    inputs = np.ascontiguousarray(inputs, dtype=float)
    classes = int(outputs.max()) + 1 if classify else 0
    if kind == "knn":
        labels = np.asarray(outputs, dtype=np.int64 if classify else float)
        return Learner("knn", (inputs, labels), classes, min(k, len(inputs)))
    from sklearn.exceptions import ConvergenceWarning

    model = estimator(kind, classify, k, hidden, epochs, seed)
    with warnings.catch_warnings():  # a fixed budget of epochs: not converging is expected
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(inputs, outputs)
    w1, w2 = model.coefs_
    b1, b2 = model.intercepts_
    return Learner("mlp", (w1, b1, w2, b2), classes)
