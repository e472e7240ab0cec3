"""The Python side of the Rust policy runtime's equality test (``tests/policy_equality.rs``).

``python py/tests/policy_reference.py OUT`` exports a randomly initialised
:class:`scaffolding.agents.dqn.QNetwork` with :func:`scaffolding.agents.dqn.export_policy`
(``OUT/policy/card.json``, ``OUT/policy/model.safetensors``), samples world observations
with their valid-action masks from random valid-action episodes, and writes what PyTorch
computes on them: ``observations.npy`` (float32, ``(n, 11)``), ``masks.npy`` (bool),
``q.npy`` (float32, ``(n, n_actions)``), ``greedy.npy`` (int64), and ``evaluation.json``, the
summary of :func:`scaffolding.agents.evaluation.evaluate_greedy`. The Rust test loads the
same policy and compares.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from scaffolding._native import Batch
from scaffolding.agents.dqn import ACTIONS, QNetwork, export_policy
from scaffolding.agents.evaluation import evaluate_greedy
from scaffolding.agents.masks import masked_argmax

SCENARIO = "extension-of-reach"
ENV = {"frame": "target-tool-goal", "action_noise": 0.1, "max_steps": 100}


def observations(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` observations and masks of 100 worlds taking random valid actions."""
    worlds = 100
    batch = Batch(n=worlds, scenario=SCENARIO, seed=seed, **ENV)
    batch.reset([None] * worlds)
    rng = np.random.default_rng(seed)
    obs, masks = [], []
    while len(obs) * worlds < n:
        obs.append(batch.distances.copy())
        masks.append(batch.action_mask.copy())
        scores = rng.random(masks[-1].shape) + masks[-1]
        batch.step(scores.argmax(axis=1))
    return np.concatenate(obs)[:n], np.concatenate(masks)[:n]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out", type=Path)
    parser.add_argument("--observations", type=int, default=10_000)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(2)
    # The DQN's initialisation (He-normal weights, zero biases) with random biases too, so
    # that every tensor matters.
    net = QNetwork(len(ACTIONS))
    with torch.no_grad():
        for name, p in net.named_parameters():
            if name.endswith("bias"):
                p.uniform_(-0.1, 0.1)
    export_policy(args.out / "policy", net, frame=ENV["frame"], env=ENV)
    obs, masks = observations(args.observations, args.seed)
    with torch.no_grad():
        q = net(torch.from_numpy(obs))
        greedy = masked_argmax(q, torch.from_numpy(masks))
    np.save(args.out / "observations.npy", obs)
    np.save(args.out / "masks.npy", masks)
    np.save(args.out / "q.npy", q.numpy())
    np.save(args.out / "greedy.npy", greedy.numpy())
    summary = evaluate_greedy(
        net, scenario=SCENARIO, env=ENV, episodes=args.episodes, seed=args.seed
    )
    (args.out / "evaluation.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
