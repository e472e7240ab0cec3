"""Steps per second of every way to run the world, in one run: ``python -m scaffolding.bench``.

For each N (default 1, 16, 64) it times, on the same random actions:

* ``loop``    N single environments (``gymnasium.make``) stepped in a Python loop;
* ``sync``    ``SyncVectorEnv`` of N single environments;
* ``async``   ``AsyncVectorEnv`` of N single environments (one process each);
* ``native``  the native vector environment (``vectorization_mode="vector_entry_point"``);
* ``rust``    ``world2d::Batch`` alone, stepped from Rust into Rust buffers on the same
  thread pool (``scaffolding._native.bench_batch``): the reference for the native one;

and prints env steps per second (world steps, i.e. N per vector step) and the ratios. It
also measures the Python overhead of one single-environment step: the same actions from the
same state, once through ``env.step`` in a Python loop and once in a Rust loop
(``World.bench_steps``: step, read the sensors, reset at episode ends), overhead =
(Python time − Rust time) / Rust time. Each figure is the best of ``--repeat`` interleaved runs
(async: one run).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast, get_args

import gymnasium as gym
import numpy as np

import scaffolding
from scaffolding import _cli, _native

Kind = Literal["loop", "sync", "async", "native", "rust"]
Obs = Literal["distance", "image", "both"]
KINDS: tuple[Kind, ...] = get_args(Kind)
_DEFAULT_OBS = cast(Obs, _native.ENV_DEFAULTS["obs"])


def _actions(n_actions: int, steps: int, n: int, seed: int) -> np.ndarray[Any, np.dtype[np.int64]]:
    return np.random.default_rng(seed).integers(0, n_actions, size=(steps, n), dtype=np.int64)


def _best(repeat: int, run: Callable[[], float]) -> float:
    return min(run() for _ in range(repeat))


def _time_loop(env_id: str, kwargs: dict[str, Any], actions: np.ndarray[Any, Any]) -> float:
    _steps, n = actions.shape
    envs = [gym.make(env_id, **kwargs) for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    rows = actions.tolist()
    start = time.perf_counter()
    for row in rows:
        for env, a in zip(envs, row, strict=True):
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
    elapsed = time.perf_counter() - start
    for env in envs:
        env.close()
    return elapsed


def _time_vector(envs: gym.vector.VectorEnv[Any, Any, Any], actions: np.ndarray[Any, Any]) -> float:
    envs.reset(seed=0)
    step = envs.step
    start = time.perf_counter()
    for row in actions:
        step(row)
    elapsed = time.perf_counter() - start
    envs.close()
    return elapsed


def _time_rust(scenario: str, kwargs: dict[str, Any], actions: np.ndarray[Any, Any]) -> float:
    return _native.bench_batch(actions, scenario=scenario, seed=0, **kwargs)


def measure(
    env_id: str = "scaffolding/ExtensionOfReach-v0",
    sizes: Sequence[int] = (1, 16, 64),
    steps: int = 2000,
    kinds: Sequence[str] = KINDS,
    repeat: int = 5,
    **kwargs: Any,
) -> dict[int, dict[str, float]]:
    """Env steps per second, ``{N: {kind: rate}}``; ``steps`` vector steps per measurement
    (a Python loop over N single environments makes ``steps`` passes)."""
    spec = gym.spec(env_id)
    scenario = {v: k for k, v in scaffolding.ENV_IDS.items()}[spec.id]
    n_actions = gym.make(env_id, **kwargs).action_space.n  # type: ignore[attr-defined]
    rates: dict[int, dict[str, float]] = {}
    for n in sizes:
        actions = _actions(n_actions, steps, n, seed=n)
        total = steps * n
        timers: dict[str, Callable[[], float]] = {
            "loop": lambda: _time_loop(env_id, kwargs, actions),
            "sync": lambda: _time_vector(
                gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs), actions
            ),
            "async": lambda: _time_vector(
                gym.make_vec(env_id, num_envs=n, vectorization_mode="async", **kwargs),
                actions,
            ),
            "native": lambda: _time_vector(
                gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs),
                actions,
            ),
            "rust": lambda: _time_rust(scenario, kwargs, actions),
        }
        # Interleaved rounds, best of each: a busy machine slows every kind alike.
        best = {kind: float("inf") for kind in kinds}
        for round_ in range(repeat):
            for kind in kinds:
                if kind != "async" or round_ == 0:  # async is slow to start: one round
                    best[kind] = min(best[kind], timers[kind]())
        rates[n] = {kind: total / best[kind] for kind in kinds}
    return rates


def single_step_overhead(
    env_id: str = "scaffolding/ExtensionOfReach-v0",
    steps: int = 20_000,
    repeat: int = 5,
    wrapped: bool = True,
    **kwargs: Any,
) -> tuple[float, float]:
    """``(rust_seconds_per_step, python_seconds_per_step)`` for the same actions from the same
    state; ``wrapped`` times ``gymnasium.make``'s env (with its wrappers), else the bare env."""
    made = gym.make(env_id, **kwargs)
    made.reset(seed=0)
    env: gym.Env[Any, Any] = made if wrapped else made.unwrapped
    actions = _actions(made.action_space.n, steps, 1, seed=1)[:, 0]  # type: ignore[attr-defined]
    as_ints = actions.tolist()
    base = made.unwrapped.world  # type: ignore[attr-defined]
    start_state = copy.deepcopy(made.unwrapped)

    def rust() -> float:
        return float(copy.deepcopy(base).bench_steps(actions))

    def python() -> float:
        made.unwrapped._world = copy.deepcopy(start_state.world)  # type: ignore[attr-defined]
        step, reset = env.step, env.reset
        begin = time.perf_counter()
        for a in as_ints:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                reset()
        return time.perf_counter() - begin

    return _best(repeat, rust) / steps, _best(repeat, python) / steps


@dataclass
class BenchArgs:
    """The flags of ``python -m scaffolding.bench``."""

    env: str = "scaffolding/ExtensionOfReach-v0"
    """environment id"""
    sizes: tuple[int, ...] = (1, 16, 64)
    """numbers of worlds N"""
    steps: int = 2000
    """vector steps per measurement"""
    repeat: int = 5
    """best of this many runs"""
    kinds: tuple[Kind, ...] = KINDS
    """ways to run the world"""
    obs: Obs = _DEFAULT_OBS
    """observation mode"""
    frame: str = _native.ENV_DEFAULTS["frame"]
    """action set (one of scaffolding.FRAMES)"""
    threads: int | None = None
    """rayon threads (None: all cores)"""
    single_steps: int = 20_000
    """steps of the single-step overhead"""


def _check(args: BenchArgs) -> str | None:
    if args.frame not in scaffolding.FRAMES:
        return f"--frame must be one of {', '.join(scaffolding.FRAMES)}, got {args.frame!r}"
    if not args.sizes:
        return "--sizes needs at least one number of worlds"
    _cli.at_least_one(
        steps=args.steps,
        repeat=args.repeat,
        single_steps=args.single_steps,
        sizes=min(args.sizes),
        threads=1 if args.threads is None else args.threads,
    )
    return None


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the benchmark."""
    args = _cli.parse(BenchArgs, argv, module="scaffolding.bench", doc=__doc__, check=_check)
    scaffolding.set_num_threads(args.threads)
    kwargs: dict[str, Any] = {"obs": args.obs, "frame": args.frame}
    print(f"{args.env}, obs={args.obs}, frame={args.frame}, {scaffolding.num_threads()} threads")

    for wrapped in (False, True):
        rust, python = single_step_overhead(args.env, args.single_steps, wrapped=wrapped, **kwargs)
        what = "gymnasium.make env" if wrapped else "bare env (.unwrapped)"
        print(
            f"single step, {what}: rust {rust * 1e6:.2f} µs, python {python * 1e6:.2f} µs, "
            f"overhead {(python - rust) * 1e6:.2f} µs = "
            f"{(python - rust) / rust:.1%} of the rust step"
        )

    rates = measure(args.env, args.sizes, args.steps, args.kinds, args.repeat, **kwargs)
    header = f"{'N':>4} " + " ".join(f"{kind:>10}" for kind in args.kinds)
    print("\nenv steps/s")
    print(header)
    for n, row in rates.items():
        print(f"{n:>4} " + " ".join(f"{row[kind]:>10.0f}" for kind in args.kinds))
    pairs = [
        (a, b)
        for a, b in [
            ("native", "rust"),
            ("native", "sync"),
            ("native", "async"),
            ("native", "loop"),
            ("sync", "loop"),
        ]
        if a in args.kinds and b in args.kinds
    ]
    if pairs:
        print("\nratios")
        print(f"{'N':>4} " + " ".join(f"{a + '/' + b:>14}" for a, b in pairs))
        for n, row in rates.items():
            print(f"{n:>4} " + " ".join(f"{row[a] / row[b]:>14.3f}" for a, b in pairs))


if __name__ == "__main__":
    _cli.run(main)
