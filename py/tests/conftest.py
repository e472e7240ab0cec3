"""Shared helpers: the registered ids, the observation modes, exact comparison."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import scaffolding

ENV_IDS = sorted(scaffolding.ENV_IDS.values())
OBS_MODES = ["distance", "image", "both"]


def same(a: Any, b: Any) -> bool:
    """Exact equality of observations, infos and step tuples: arrays must agree in dtype,
    shape and every bit."""
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict)
            and isinstance(b, dict)
            and a.keys() == b.keys()
            and all(same(a[k], b[k]) for k in a)
        )
    if isinstance(a, (tuple, list)) or isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


@pytest.fixture(params=ENV_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return str(request.param)
