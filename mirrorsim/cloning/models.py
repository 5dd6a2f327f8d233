"""The two cloned learners, fitted by scikit-learn and kept as the arrays they predict with.

``bc_knn``: a k-nearest-neighbour (``KNeighborsClassifier`` / ``KNeighborsRegressor``, uniform
weights, Euclidean); ``bc_mlp``: a multilayer perceptron of one hidden layer of rectified units
(``MLPClassifier`` / ``MLPRegressor``, Adam), seeded from the run's seed. A classifier chooses one
of the learner's own commands (the B21's), a regressor a target vector (the humanoid's). Each
prediction is :mod:`.predict`'s compiled function on the fitted arrays.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import predict as _predict


@dataclass(eq=False)
class Learner:
    """A fitted learner as its prediction reads it.

    Attributes:
        kind: ``knn`` or ``mlp``.
        arrays: ``knn``: the training inputs ``(N, dim)`` and their labels (class indices,
            ``(N,)`` int64) or targets ``(N, out)``; ``mlp``: its weights and biases, input to
            hidden then hidden to output.
        classes: the number of classes of a classifier; 0 for a regressor.
        k: the neighbours a ``knn`` asks.
    """

    kind: str
    arrays: tuple
    classes: int
    k: int = 1

    def __post_init__(self) -> None:
        self.arrays = tuple(np.ascontiguousarray(a) for a in self.arrays)
        if self.kind == "knn":  # the neighbours' squared distances and rows
            self._scratch = (np.empty(self.k), np.empty(self.k, dtype=np.int64))
        else:  # the hidden layer and the output
            self._scratch = (np.empty(self.arrays[0].shape[1]), np.empty(self.arrays[2].shape[1]))
        self._counts = np.zeros(max(self.classes, 1), dtype=np.int64)
        # after the first prediction the neighbours' rows bound the next search (the same answer)
        self._warm = False

    @property
    def out_dim(self) -> int:
        """The length of a regressor's prediction."""
        return int(self.arrays[1].shape[1] if self.kind == "knn" else self.arrays[2].shape[1])

    def predict_class(self, x: np.ndarray) -> int:
        """The class index ``x`` is given (a classifier)."""
        x = np.ascontiguousarray(x, dtype=float)
        a, (s0, s1) = self.arrays, self._scratch
        if self.kind == "knn":
            c = _predict.knn_class(a[0], a[1], self.classes, x, s0, s1, self._counts, self._warm)
            self._warm = True
            return int(c)
        return int(_predict.mlp_class(a[0], a[1], a[2], a[3], x, s0, s1))

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The target vector ``x`` is given (a regressor), a new array."""
        x = np.ascontiguousarray(x, dtype=float)
        a, (s0, s1) = self.arrays, self._scratch
        out = np.empty(self.out_dim)
        if self.kind == "knn":
            _predict.knn_mean(a[0], a[1], x, s0, s1, out, self._warm)
            self._warm = True
        else:
            _predict.mlp_output(a[0], a[1], a[2], a[3], x, s0, out)
        return out


def fit(
    kind: str,
    inputs: np.ndarray,
    outputs: np.ndarray,
    classify: bool,
    k: int,
    hidden: int,
    epochs: int,
    seed: int,
):
    """Fit learner ``kind`` (``knn``, ``mlp``) on ``inputs -> outputs`` with scikit-learn.

    Args:
        inputs: ``(N, dim)``, what the learner perceived.
        outputs: ``(N,)`` class indices (``classify``) or ``(N, out)`` targets.
        k: the neighbours of ``knn`` (at most ``N``).
        hidden: the hidden units of ``mlp``.
        epochs: the most passes of ``mlp``'s Adam over the data.
        seed: ``mlp``'s ``random_state`` (its initial weights and its batches).

    Returns:
        ``(learner, estimator)``: the :class:`Learner` and the fitted scikit-learn estimator.
    """
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neighbors import KNeighborsClassifier, KNeighborsRegressor
    from sklearn.neural_network import MLPClassifier, MLPRegressor

    inputs = np.ascontiguousarray(inputs, dtype=float)
    classes = int(outputs.max()) + 1 if classify else 0
    if kind == "knn":
        k = min(k, len(inputs))
        model = (KNeighborsClassifier if classify else KNeighborsRegressor)(n_neighbors=k)
        model.fit(inputs, outputs)
        labels = np.asarray(outputs, dtype=np.int64 if classify else float)
        return Learner("knn", (inputs, labels), classes, k), model
    options = dict(hidden_layer_sizes=(hidden,), max_iter=epochs, random_state=seed)
    model = (MLPClassifier if classify else MLPRegressor)(**options)
    with warnings.catch_warnings():  # a fixed budget of epochs: not converging is expected
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(inputs, outputs)
    w1, w2 = model.coefs_
    b1, b2 = model.intercepts_
    return Learner("mlp", (w1, b1, w2, b2), classes), model
