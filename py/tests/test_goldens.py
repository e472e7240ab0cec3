"""Golden outputs of the Python package at fixed seeds.

Contract: a refactoring leaves these digests unchanged (the Rust pipelines' goldens are in
``tests/goldens.json``). If a change of results is deliberate, replace the digest with the one
the failure prints and say in the commit why the results changed.
"""

import hashlib

import numpy as np

from scaffolding.infotheory import kmeans

KMEANS_CENTROIDS = "f123542ea8881359"
KMEANS_LABELS = "683c64a1debaad86"


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


def test_kmeans_centroids_and_labels_are_the_golden_ones() -> None:
    points = np.random.default_rng(12).normal(size=(3000, 7)).astype(np.float32)
    result = kmeans(points, 40, seed=5)
    assert (result.iterations, _digest(result.centroids), _digest(result.labels)) == (
        26,
        KMEANS_CENTROIDS,
        KMEANS_LABELS,
    )
