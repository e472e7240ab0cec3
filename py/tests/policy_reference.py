"""The Python side of the Rust policy runtime's equality test (``tests/policy_equality.rs``).

``python py/tests/policy_reference.py OUT`` exports a randomly initialised DQN in the policy
format (``OUT/policy/card.json``, ``OUT/policy/model.safetensors``), samples world
observations with their valid-action masks from random valid-action episodes, and writes what
PyTorch computes on them: ``observations.npy`` (float32, ``(n, 11)``), ``masks.npy`` (bool),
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
from safetensors.torch import save_file

from scaffolding._native import Batch
from scaffolding.agents.evaluation import evaluate_greedy, greedy_actions

SCENARIO = "extension-of-reach"
ENV = {"frame": "target-tool-goal", "action_noise": 0.1, "max_steps": 100}
HIDDEN = (256, 256, 256)
N_ACTIONS = 11


class Dqn(torch.nn.Module):
    """The policy format's DQN: hidden layers on the six distances, a head on the last hidden
    layer's output and the one-hot location."""

    def __init__(self) -> None:
        super().__init__()
        widths = (6, *HIDDEN)
        self.hidden = torch.nn.ModuleList(
            torch.nn.Linear(a, b) for a, b in zip(widths, widths[1:], strict=False)
        )
        self.head = torch.nn.Linear(HIDDEN[-1] + 5, N_ACTIONS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x[:, :6]
        for layer in self.hidden:
            h = torch.relu(layer(h))
        q: torch.Tensor = self.head(torch.cat([h, x[:, 6:11]], dim=1))
        return q


def export(net: Dqn, directory: Path) -> None:
    directory.mkdir(parents=True)
    save_file({k: v.contiguous() for k, v in net.state_dict().items()}, directory / "model.safetensors")
    card = {
        "format": "scaffolding-policy",
        "version": 1,
        "architecture": "dqn",
        "scenario": SCENARIO,
        "frame": ENV["frame"],
        "env": ENV,
        "observation": {"kind": "distance", "size": 11, "continuous": 6, "one_hot": 5},
        "hidden": list(HIDDEN),
        "n_actions": N_ACTIONS,
        "actions": [f"action-{i}" for i in range(N_ACTIONS)],
    }
    (directory / "card.json").write_text(json.dumps(card, indent=2))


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
    net = Dqn()
    export(net, args.out / "policy")
    obs, masks = observations(args.observations, args.seed)
    with torch.no_grad():
        q = net(torch.from_numpy(obs))
        greedy = greedy_actions(q, torch.from_numpy(masks))
    np.save(args.out / "observations.npy", obs)
    np.save(args.out / "masks.npy", masks)
    np.save(args.out / "q.npy", q.numpy())
    np.save(args.out / "greedy.npy", greedy.numpy())
    summary = evaluate_greedy(net, scenario=SCENARIO, env=ENV, episodes=args.episodes, seed=args.seed)
    (args.out / "evaluation.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
