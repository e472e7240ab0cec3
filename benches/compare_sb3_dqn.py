#!/usr/bin/env python3
"""Compare the training speed of Stable-Baselines3's DQN with ours (``scaffolding.agents.dqn``).

Both learn ``--steps`` steps of Extension-of-Reach (target-tool-goal frame) on one torch
thread, in the same run, with the same network (Fig. 8.8: three 256-unit ReLU layers on the
six distances, the one-hot location joined to the last layer's features, a linear head; for
SB3 as a features extractor with an empty ``net_arch``), the same replay buffer (10⁵
transitions), minibatch (32), one gradient step per environment step from step
``--learning-starts`` on, a target copy every 200 steps, Adam at 2.5·10⁻⁴, γ = 0.95 and ε
decaying linearly from 1 to 0.1 over the run. SB3 learns on ``gym.make``'s environment as a user
would; it ignores the action masks, which ours computes and honours (extra work on our side).
Ours evaluates once, at the end, with one greedy episode (included in its time); SB3 does not
evaluate. The script prints the steps per second of each and the ratio ours / SB3.

    .venv/bin/python benches/compare_sb3_dqn.py                 # 20 000 steps each
    .venv/bin/python benches/compare_sb3_dqn.py --steps 50000 --json

Time it on a quiet machine: both sides are single-threaded.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

import scaffolding  # noqa: F401 (registers the environments)
from scaffolding.agents import dqn


class Fig88Features(BaseFeaturesExtractor):
    """The network of Fig. 8.8 up to its head: ReLU layers on the distances, then the one-hot."""

    def __init__(self, observation_space: gym.spaces.Box) -> None:
        super().__init__(observation_space, features_dim=256 + dqn.ONE_HOT)
        self.hidden = nn.Sequential(
            nn.Linear(dqn.CONTINUOUS, 256),
            nn.ReLU(),
            nn.Linear(256, 256),
            nn.ReLU(),
            nn.Linear(256, 256),
            nn.ReLU(),
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        h = self.hidden(obs[:, : dqn.CONTINUOUS])
        return torch.cat([h, obs[:, dqn.CONTINUOUS :]], dim=1)


def time_sb3(steps: int, learning_starts: int, seed: int) -> float:
    """Steps per second of SB3's DQN."""
    model = DQN(
        "MlpPolicy",
        gym.make("scaffolding/ExtensionOfReach-v0"),
        learning_rate=2.5e-4,
        buffer_size=100_000,
        learning_starts=learning_starts,
        batch_size=32,
        gamma=0.95,
        train_freq=1,
        gradient_steps=1,
        target_update_interval=200,
        exploration_fraction=1.0,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.1,
        policy_kwargs={
            "features_extractor_class": Fig88Features,
            "net_arch": [],
            "optimizer_class": torch.optim.Adam,
        },
        seed=seed,
        device="cpu",
    )
    started = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - started)


def time_ours(steps: int, learning_starts: int, seed: int) -> float:
    """Steps per second of ours."""
    args = dqn.Args(
        steps=steps,
        seed=seed,
        learning_starts=learning_starts,
        epsilon_decay_steps=steps,
        eval_points=1,
        eval_episodes=1,
        progress=False,
    )
    started = time.perf_counter()
    dqn.train(args)
    return steps / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps each (20000)")
    parser.add_argument(
        "--learning-starts", type=int, default=1000, help="steps before learning (1000)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    torch.set_num_threads(1)
    sb3 = time_sb3(args.steps, args.learning_starts, args.seed)
    ours = time_ours(args.steps, args.learning_starts, args.seed)
    result = {
        "steps": args.steps,
        "sb3_steps_per_second": sb3,
        "ours_steps_per_second": ours,
        "ratio": ours / sb3,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"Stable-Baselines3 DQN: {sb3:8.0f} steps/s")
        print(f"scaffolding DQN:       {ours:8.0f} steps/s")
        print(f"ratio (ours / SB3):    {ours / sb3:8.2f}x")


if __name__ == "__main__":
    main()
