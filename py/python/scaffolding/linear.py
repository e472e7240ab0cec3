"""Linear Q(λ) learners on the tool-use world (§2.4, §8.5.1, §9.1 of the thesis).

The learners themselves run in Rust (crate ``linear_rl``); this module is the Python door to
``scaffolding train-linear``.
"""

from __future__ import annotations

from typing import Any

from scaffolding import _native
from scaffolding.infotheory import _count, _name, _seed


def train(
    *,
    scenario: str = _native.DEFAULT_SCENARIO,
    frame: str = _native.ENV_DEFAULTS["frame"],
    repr: str = "fsr",
    preset: str = "auto",
    steps: int = 500_000,
    eval_points: int = 25,
    eval_episodes: int = 100,
    runs: int = 20,
    seed: int = 0,
) -> dict[str, Any]:
    """Trains ``runs`` independent Watkins Q(λ) learners and evaluates them as the thesis does.

    ``repr`` is ``"fsr"`` (310 fixed sparse features) or ``"rbf"`` (Gaussian RBFs); ``preset``
    is ``"auto"``/``"tuned"`` (our parameters for this geometry), ``"thesis"`` (Tab. B.2–B.7
    for the frame), ``"FRAME/REPR"`` or the path of a JSON parameter file. Each run learns
    for ``steps`` steps and is evaluated at ``eval_points`` points with ``eval_episodes`` greedy
    episodes. Returns the report of ``scaffolding train-linear --json`` as a dict, with
    ``r_global_mean``, ``r_global_sem``, ``steps_to_threshold`` (``None`` if 80 % success is
    never reached), ``final_success_rate``, the mean curve and ``wall_seconds``. Runs go in
    parallel on the package's thread pool; the result does not depend on the thread count.

    >>> report = train(steps=2000, eval_points=2, eval_episodes=5, runs=2, seed=1)
    >>> sorted(k for k in report if k.startswith("r_global"))
    ['r_global_mean', 'r_global_sem']
    """
    return _native.train_linear(
        scenario=_name("scenario", scenario),
        frame=_name("frame", frame),
        repr=_name("repr", repr),
        preset=_name("preset", preset),
        steps=_count("steps", steps, 1),
        eval_points=_count("eval_points", eval_points, 1),
        eval_episodes=_count("eval_episodes", eval_episodes, 1),
        runs=_count("runs", runs, 1),
        seed=_seed(seed),
    )
