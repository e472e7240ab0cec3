"""Evaluation of a DQN and an RAA3C policy: the Rust policy runtime against Python, in one run.

    python benches/compare_policy.py [--agent dqn|raa3c|both] [--episodes 10000]
        [--raa3c-episodes 64] [--threads 2] [--load] [--repeat 1]

needs the CLI built with the feature ``torch`` (``--bin``, see the README) and the Python
package with the ``torch`` extra. Without ``--dqn``/``--raa3c`` it exports randomly initialised
networks (:class:`scaffolding.agents.dqn.QNetwork` in Extension-of-Reach,
:class:`scaffolding.agents.raa3c.RAA3C` in Tool-Centered, six glimpses) into a temporary
directory. For each agent it times, on ``--threads`` threads (world pool and torch alike):

* ``rust``: ``scaffolding evaluate --policy DIR --threads T --json``, its own wall time
  (loading and process start excluded), with libtorch's threads as the runtime sizes them
  (``evaluation::TORCH_THREADS``: one);
* ``rust, torch T``: the same with ``--torch-threads T``: the world pool's and libtorch's
  threads both sized to the machine, which is what the runtime did before;
* ``python``: the same episodes from Python on the native batch, one forward pass per chunk
  of worlds and step, as Rust takes them (:func:`scaffolding.agents.evaluation.evaluate_greedy` for the DQN;
  ``py/tests/raa3c_reference.py``'s ``evaluate`` for the RAA3C, drawn actions and glimpses);
  the digests must agree with Rust's;
* ``own``: the agent's own evaluation — the DQN's batched one,
  :func:`scaffolding.agents.dqn.evaluate` (one greedy episode in each of N worlds of the vector
  environment), or the RAA3C's, :func:`scaffolding.agents.raa3c.evaluate` (one environment,
  one image per forward pass; on ``min(episodes, 16)`` episodes, its rate scaled per episode);
* ``forward``: PyTorch's forward passes alone over the observations of the ``python`` run,
  step by step, each step's chunks joined again into one forward pass (the bound that no
  evaluation on this network passes);
* for the DQN also ``python, torch 1`` and ``forward, torch 1``: the same with torch on one
  thread, the runtime's choice for the DQN (Python suffers the same oversubscription);

and prints episodes per second of each and the ratios to Rust. ``--load`` runs all of it
beside a CPU load of its own: two processes spinning in Python for as long as the
measurements take (another job sharing the cores). Each figure is the best of ``--repeat``
runs. Say what else ran on the machine when you quote a figure.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import scaffolding
import torch
from scaffolding.agents import dqn, raa3c
from scaffolding.agents.evaluation import WIDTH, chunks, evaluate_greedy
from scaffolding.vector import ExtensionOfReachVectorEnv

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "py" / "tests"))
import raa3c_reference


def _spin(stop: Any) -> None:
    x = 0
    while not stop.is_set():
        for _ in range(10_000):
            x += 1


@contextmanager
def cpu_load(processes: int) -> Iterator[None]:
    """``processes`` busy processes for the duration of the block."""
    context = multiprocessing.get_context("spawn")
    stop = context.Event()
    workers = [
        context.Process(target=_spin, args=(stop,), daemon=True)
        for _ in range(processes)
    ]
    for w in workers:
        w.start()
    try:
        yield
    finally:
        stop.set()
        for w in workers:
            w.join()


def rust(
    binary: Path, policy: Path, episodes: int, threads: int, extra: list[str]
) -> dict[str, Any]:
    command = [
        str(binary),
        "evaluate",
        "--policy",
        str(policy),
        "--episodes",
        str(episodes),
    ]
    command += ["--threads", str(threads), "--json", *extra]
    out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    summary: dict[str, Any] = json.loads(out)
    return summary


def best(runs: int, run: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    return min((run() for _ in range(runs)), key=lambda s: s["wall_seconds"])


def whole_steps(
    recorded: list[tuple[Any, ...]], episodes: int
) -> list[tuple[Any, ...]]:
    """The forward passes' inputs of ``recorded`` chunks, joined step by step."""
    per_step = len(chunks(min(episodes, WIDTH)))
    return [
        tuple(
            torch.cat(parts) for parts in zip(*recorded[k : k + per_step], strict=True)
        )
        for k in range(0, len(recorded), per_step)
    ]


def timed_forward(batches: list[tuple[Any, ...]], forward: Callable[..., Any]) -> float:
    """Seconds of ``forward`` over every batch, in order."""
    with torch.no_grad():
        start = time.perf_counter()
        for batch in batches:
            forward(*batch)
        return time.perf_counter() - start


def report(
    name: str,
    episodes: int,
    threads: int,
    results: dict[str, float],
    ours: dict[str, Any],
) -> None:
    print(
        f"{name}: {episodes} episodes, {threads} threads, "
        f"mean length {ours['mean_episode_length']:.1f}, success {ours['success_rate']:.3f}, "
        f"digest {ours['digest']} (rust = python)"
    )
    for kind, rate in results.items():
        print(
            f"  {kind:>16}: {rate:10.1f} episodes/s   rust / {kind} = {results['rust'] / rate:.2f}"
        )


def bench_dqn(args: argparse.Namespace, tmp: Path) -> None:
    policy = args.dqn
    if policy is None:
        torch.manual_seed(args.seed)
        env = {"frame": "target-tool-goal", "action_noise": 0.1, "max_steps": 100}
        policy = dqn.export_policy(
            tmp / "dqn", dqn.QNetwork(len(dqn.ACTIONS)), frame=env["frame"], env=env
        )
    if not (policy / "card.json").is_file():
        policy = policy / "policy"
    network, card = dqn.load_policy(policy)
    network.eval()
    env_args = dict(card["env"])
    n, t = args.episodes, args.threads
    results: dict[str, float] = {}
    ours = best(args.repeat, lambda: rust(args.bin, policy, n, t, []))
    results["rust"] = ours["episodes_per_s"]
    other = best(
        args.repeat, lambda: rust(args.bin, policy, n, t, ["--torch-threads", str(t)])
    )
    results[f"rust, torch {t}"] = other["episodes_per_s"]
    batches: list[tuple[Any, ...]] = []

    def recording(x: torch.Tensor) -> torch.Tensor:
        batches.append((x.clone(),))
        out: torch.Tensor = network(x)
        return out

    python = best(
        args.repeat,
        lambda: evaluate_greedy(
            network, scenario=card["scenario"], env=env_args, episodes=n, seed=0
        ),
    )
    results["python"] = python["episodes_per_s"]
    # Python with the runtime's choice too: torch on one thread beside the world pool.
    torch.set_num_threads(1)
    python_one = best(
        args.repeat,
        lambda: evaluate_greedy(
            network, scenario=card["scenario"], env=env_args, episodes=n, seed=0
        ),
    )
    torch.set_num_threads(t)
    results["python, torch 1"] = python_one["episodes_per_s"]
    if python["digest"] != ours["digest"] or other["digest"] != ours["digest"]:
        sys.exit(
            f"the digests differ: rust {ours['digest']}, {other['digest']}, python {python['digest']}"
        )
    evaluate_greedy(
        recording, scenario=card["scenario"], env=env_args, episodes=n, seed=0
    )
    batches = whole_steps(batches, n)
    own = getattr(dqn, "evaluate", None)
    if own is not None:
        fastest = float("inf")
        for _ in range(args.repeat):
            envs = ExtensionOfReachVectorEnv(n, **env_args)
            start = time.perf_counter()
            own(network, envs, args.seed)
            fastest = min(fastest, time.perf_counter() - start)
            envs.close()
        results["own (dqn)"] = n / fastest
    results["forward"] = n / min(
        timed_forward(batches, network) for _ in range(args.repeat)
    )
    torch.set_num_threads(1)
    results["forward, torch 1"] = n / min(
        timed_forward(batches, network) for _ in range(args.repeat)
    )
    torch.set_num_threads(t)
    report("dqn", n, t, results, ours)


def bench_raa3c(args: argparse.Namespace, tmp: Path) -> None:
    policy = args.raa3c
    if policy is None:
        torch.manual_seed(args.seed)
        env = raa3c.make_env()
        shape = raa3c.Shape(int(env.action_space.n), 6, 0.8, 40, 3, False, 0.01)  # type: ignore[attr-defined]
        env.close()
        policy = tmp / "raa3c"
        raa3c.export_policy(raa3c.RAA3C(shape), policy)
    if not (policy / "card.json").is_file():
        policy = policy / "policy"
    model = raa3c.load_policy(policy)
    model.eval()
    card = json.loads((policy / "card.json").read_text())
    env_args = card["env"]["arguments"]
    n, t = args.raa3c_episodes, args.threads
    results: dict[str, float] = {}
    ours = best(args.repeat, lambda: rust(args.bin, policy, n, t, ["--sample"]))
    results["rust"] = ours["episodes_per_s"]
    other = best(
        args.repeat,
        lambda: rust(args.bin, policy, n, t, ["--sample", "--torch-threads", str(t)]),
    )
    results[f"rust, torch {t}"] = other["episodes_per_s"]
    batches: list[tuple[Any, ...]] = []
    act = raa3c_reference.act

    def recording(
        model: Any, images: Any, masks: Any, **kw: Any
    ) -> dict[str, torch.Tensor]:
        batches.append((images.clone(), masks.clone(), kw["draws"].clone()))
        return act(model, images, masks, **kw)

    def python_run() -> dict[str, Any]:
        return raa3c_reference.evaluate(
            model, env=env_args, episodes=n, seed=0, sample=True
        )

    python = best(args.repeat, python_run)
    results["python"] = python["episodes_per_s"]
    if python["digest"] != ours["digest"] or other["digest"] != ours["digest"]:
        sys.exit(
            f"the digests differ: rust {ours['digest']}, {other['digest']}, python {python['digest']}"
        )
    raa3c_reference.act = recording  # type: ignore[assignment]
    try:
        python_run()
    finally:
        raa3c_reference.act = act  # type: ignore[assignment]
    batches = whole_steps(batches, n)
    few = min(n, 16)
    fastest = float("inf")
    for _ in range(args.repeat):
        start = time.perf_counter()
        raa3c.evaluate(model, few, (args.seed, 2))
        fastest = min(fastest, time.perf_counter() - start)
    results["own (raa3c)"] = few / fastest

    def forward(images: Any, masks: Any, draws: Any) -> None:
        act(model, images, masks, draws=draws, sample=True)

    results["forward"] = n / min(
        timed_forward(batches, forward) for _ in range(args.repeat)
    )
    report("raa3c", n, t, results, ours)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agent", choices=("dqn", "raa3c", "both"), default="both")
    parser.add_argument(
        "--dqn", type=Path, help="DQN run or policy directory (default: random)"
    )
    parser.add_argument(
        "--raa3c", type=Path, help="RAA3C run or policy directory (default: random)"
    )
    parser.add_argument("--episodes", type=int, default=10_000, help="DQN episodes")
    parser.add_argument("--raa3c-episodes", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--load", action="store_true", help="beside two busy processes")
    parser.add_argument("--bin", type=Path, default=ROOT / "target/release/scaffolding")
    args = parser.parse_args()
    scaffolding.set_num_threads(args.threads)
    torch.set_num_threads(args.threads)
    print(
        f"{'with' if args.load else 'without'} a 2-process CPU load beside it; "
        f"torch {torch.__version__}, {multiprocessing.cpu_count()} cores"
    )
    with tempfile.TemporaryDirectory() as tmp, cpu_load(2 if args.load else 0):
        if args.agent in ("dqn", "both"):
            bench_dqn(args, Path(tmp))
        if args.agent in ("raa3c", "both"):
            bench_raa3c(args, Path(tmp))


if __name__ == "__main__":
    main()
