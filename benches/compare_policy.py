"""Greedy evaluation of a DQN policy: the Rust policy runtime against Python, in one run.

    python benches/compare_policy.py [--policy DIR] [--episodes 10000] [--threads 2]

needs the CLI built with the feature ``torch`` (see the README) and the Python package with the
``torch`` extra. Without ``--policy`` it exports a randomly initialised
:class:`scaffolding.agents.dqn.QNetwork` (in the world's default Extension-of-Reach) into a
temporary directory. It times, on ``--threads`` threads (world pool and
torch alike):

* ``rust``: ``scaffolding evaluate --policy DIR --episodes N --threads T --json``, its own
  wall time (loading and process start excluded);
* ``python``: :func:`scaffolding.agents.evaluation.evaluate_greedy`, the same episodes from
  Python on the native batch (the digests must agree);
* ``dqn``: the DQN's own batched evaluation, :func:`scaffolding.agents.dqn.evaluate` (one
  greedy episode in each of N worlds of the native vector environment, one forward pass per
  step), where that function exists;

and prints episodes per second of each and the ratios to Rust. Each figure is the best of
``--repeat`` runs. Time it on a quiet machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import scaffolding
import torch
from scaffolding.agents import dqn
from scaffolding.agents.evaluation import evaluate_greedy
from scaffolding.vector import ExtensionOfReachVectorEnv

ROOT = Path(__file__).resolve().parent.parent


def rust(binary: Path, policy: Path, episodes: int, threads: int) -> dict[str, Any]:
    command = [
        str(binary),
        "evaluate",
        "--policy",
        str(policy),
        "--episodes",
        str(episodes),
    ]
    command += ["--threads", str(threads), "--json"]
    out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    summary: dict[str, Any] = json.loads(out)
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--policy", type=Path, help="run or policy directory (default: random)"
    )
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--bin", type=Path, default=ROOT / "target/release/scaffolding")
    args = parser.parse_args()
    scaffolding.set_num_threads(args.threads)
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        policy = args.policy
        if policy is None:
            torch.manual_seed(args.seed)
            env = {"frame": "target-tool-goal", "action_noise": 0.1, "max_steps": 100}
            policy = dqn.export_policy(
                Path(tmp) / "policy",
                dqn.QNetwork(len(dqn.ACTIONS)),
                frame=env["frame"],
                env=env,
            )
        if not (policy / "card.json").is_file():
            policy = policy / "policy"
        network, card = dqn.load_policy(policy)
        network.eval()
        env_args = dict(card["env"])

        results: dict[str, float] = {}
        ours = min(
            (
                rust(args.bin, policy, args.episodes, args.threads)
                for _ in range(args.repeat)
            ),
            key=lambda s: s["wall_seconds"],
        )
        results["rust"] = ours["episodes_per_s"]
        python = min(
            (
                evaluate_greedy(
                    network,
                    scenario=card["scenario"],
                    env=env_args,
                    episodes=args.episodes,
                    seed=args.seed,
                )
                for _ in range(args.repeat)
            ),
            key=lambda s: s["wall_seconds"],
        )
        results["python"] = python["episodes_per_s"]
        if python["digest"] != ours["digest"]:
            sys.exit(
                f"the digests differ: rust {ours['digest']}, python {python['digest']}"
            )
        own = getattr(dqn, "evaluate", None)
        if own is not None:
            best = float("inf")
            for _ in range(args.repeat):
                envs = ExtensionOfReachVectorEnv(args.episodes, **env_args)
                start = time.perf_counter()
                own(network, envs, args.seed)
                best = min(best, time.perf_counter() - start)
                envs.close()
            results["dqn"] = args.episodes / best
    print(
        f"{args.episodes} greedy episodes, {args.threads} threads, "
        f"mean length {ours['mean_episode_length']:.1f}, success {ours['success_rate']:.3f}, "
        f"digest {ours['digest']} (rust = python)"
    )
    for kind, rate in results.items():
        ratio = results["rust"] / rate
        print(f"{kind:>7}: {rate:10.1f} episodes/s   rust / {kind} = {ratio:.2f}")


if __name__ == "__main__":
    main()
