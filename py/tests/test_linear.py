"""scaffolding.linear: the linear learners from Python."""

from __future__ import annotations

import pytest

import scaffolding
from scaffolding import linear

SMALL = dict(steps=2000, eval_points=2, eval_episodes=5, runs=2)


def test_train_reports_the_protocol_figures() -> None:
    report = linear.train(seed=3, **SMALL)
    for key in (
        "r_global_mean",
        "r_global_sem",
        "steps_to_threshold",
        "final_success_rate",
        "reward_mean",
        "wall_seconds",
    ):
        assert key in report
    assert len(report["reward_mean"]) == 2
    assert 0.0 <= report["final_success_rate"] <= 1.0


def test_train_is_reproducible() -> None:
    def without_timing(report: dict[str, object]) -> list[dict[str, object]]:
        runs = report["runs"]
        assert isinstance(runs, list)
        return [{k: v for k, v in run.items() if k != "wall_seconds"} for run in runs]

    a = linear.train(seed=5, repr="rbf", **SMALL)
    b = linear.train(seed=5, repr="rbf", **SMALL)
    assert without_timing(a) == without_timing(b)
    assert a["reward_mean"] == b["reward_mean"]


@pytest.mark.parametrize(
    ("kwargs", "exception"),
    [
        ({"frame": "polar"}, scaffolding.UnknownNameError),
        ({"repr": "tiles"}, scaffolding.UnknownNameError),
        ({"preset": "no-such-preset"}, scaffolding.UnknownNameError),
        ({"steps": 0}, scaffolding.InvalidConfigError),
        ({"runs": 1.5}, scaffolding.InvalidConfigError),
        ({"seed": -1}, scaffolding.InvalidConfigError),
    ],
)
def test_bad_arguments_raise_documented_errors(
    kwargs: dict[str, object], exception: type[Exception]
) -> None:
    args: dict[str, object] = {**SMALL, **kwargs}
    with pytest.raises(exception):
        linear.train(**args)  # type: ignore[arg-type]
