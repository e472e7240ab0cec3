"""The greedy evaluation that the Rust policy runtime reproduces (its equality with Rust is
tested in ``tests/policy_equality.rs``)."""

from __future__ import annotations

import hashlib
from typing import Any

import pytest

torch = pytest.importorskip("torch")

import scaffolding  # noqa: E402
from scaffolding.agents.dqn import ACTIONS, QNetwork  # noqa: E402
from scaffolding.agents.evaluation import WIDTH, action_digest, evaluate_greedy  # noqa: E402

ENV = {"frame": "target-tool-goal", "action_noise": 0.1, "max_steps": 30}


def _evaluate(episodes: int, seed: int = 5) -> dict[str, Any]:
    torch.manual_seed(3)
    network = QNetwork(len(ACTIONS), hidden=(16, 16))
    return evaluate_greedy(
        network, scenario="extension-of-reach", env=ENV, episodes=episodes, seed=seed
    )


def test_the_digest_hashes_each_episodes_length_and_actions_in_order() -> None:
    expected = hashlib.sha256(b"\x02\x00\x00\x00\x01\x02\x00\x00\x00\x00").hexdigest()[:16]
    assert action_digest([b"\x01\x02", b""]) == expected
    assert action_digest([b"", b"\x01\x02"]) != expected


def test_evaluations_do_not_depend_on_the_thread_count() -> None:
    threads = scaffolding.num_threads()
    try:
        scaffolding.set_num_threads(1)
        one = _evaluate(300)
        scaffolding.set_num_threads(2)
        two = _evaluate(300)
    finally:
        scaffolding.set_num_threads(threads)
    assert one["digest"] == two["digest"]
    assert one["steps"] == two["steps"]
    assert one["worlds"] == WIDTH


def test_summaries_count_every_episode() -> None:
    summary = _evaluate(7)
    assert summary["episodes"] == 7
    assert summary["worlds"] == 7
    assert 7 <= int(summary["steps"]) <= 7 * ENV["max_steps"]
    assert summary["mean_episode_length"] == int(summary["steps"]) / 7
    assert _evaluate(7, seed=6)["digest"] != summary["digest"]
