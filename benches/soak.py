"""Soak test: long runs must not leak. ``python benches/soak.py [--short] [--json]``.

Three phases, each timed and with the process's resident set size (RSS, ``/proc/self/statm``)
read after a warm-up (the first tenth of the phase: buffers, thread pool and allocator
caches are in place by then) and at its end:

* ``vector``: the native vector environment (64 Single-Object worlds, random actions, resets
  by its own autoreset) for ``--vector-steps`` world steps (default 10⁷);
* ``single``: the Gymnasium single environment for ``--single-steps`` steps (default 10⁶),
  with ``reset()`` at every episode end;
* ``mcap``: ``--mcap-files`` glance datasets (default 10⁴) written once, then each opened,
  read and closed with ``scaffolding.tactile.GlanceFile`` (every other one in recovery mode).

A phase whose RSS grows by more than ``--max-growth`` (default 5 %) from its warm-up to its
end fails the run (exit status 1). ``--short`` (CI) runs 2·10⁵, 2·10⁴ and 500. Run it on a
quiet machine (``nice`` is fine): it is one thread apart from the vector environment's pool.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import scaffolding
from scaffolding.tactile import GlanceFile, write_glances

ENVS = 64
ENV_ID = "scaffolding/SingleObject-v0"


def rss_bytes() -> int:
    """The current resident set size of this process."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def soak(name: str, units: int, run: Callable[[int], Iterator[int]]) -> dict[str, Any]:
    """Drives ``run(units)``, a generator that yields the units done so far after each piece of
    work, and reads the RSS once a tenth of the units is done and at the end."""
    start_rss = 0
    started = time.perf_counter()
    for done in run(units):
        if not start_rss and done >= units // 10:
            start_rss = rss_bytes()
    end_rss = rss_bytes()
    seconds = time.perf_counter() - started
    return {
        "phase": name,
        "units": units,
        "seconds": seconds,
        "rss_start_mib": start_rss / 2**20,
        "rss_end_mib": end_rss / 2**20,
        "growth": (end_rss - start_rss) / start_rss,
    }


def vector(steps: int) -> Iterator[int]:
    """Native vector environment: ``steps`` world steps, ``ENVS`` at a time."""
    envs = gym.make_vec(ENV_ID, num_envs=ENVS, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    envs.reset(seed=0)
    n_actions = int(envs.single_action_space.n)  # type: ignore[attr-defined]
    for done in range(ENVS, steps + 1, ENVS):
        envs.step(rng.integers(n_actions, size=ENVS))
        yield done
    envs.close()


def single(steps: int) -> Iterator[int]:
    """Single environment: ``steps`` steps with a reset at every episode end."""
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(1)
    env.reset(seed=1)
    actions = rng.integers(int(env.action_space.n), size=steps)  # type: ignore[attr-defined]
    for done, a in enumerate(actions.tolist(), start=1):
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
        yield done
    env.close()


def mcap(files: int) -> Iterator[int]:
    """Writes ``files`` small glance datasets, then opens, reads and closes each once."""
    rng = np.random.default_rng(2)
    n = 8
    with tempfile.TemporaryDirectory(prefix="soak-mcap-") as tmp:
        paths = [Path(tmp) / f"glances-{i}.mcap" for i in range(files)]
        for i, path in enumerate(paths):
            write_glances(
                path,
                objects=["edge", "flat"] * (n // 2),
                poses=rng.uniform(-1, 1, size=(n, 2)),
                events=["tactile"] * n,
                depths=rng.uniform(0, 1, size=n),
                pressure=rng.uniform(0, 1, size=(n, 16, 16)),
                seed=i,
            )
        for i, path in enumerate(paths):
            data = GlanceFile(path, recover=i % 2 == 1)
            assert len(data) == n and data.damage is None
            del data
            yield i + 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--vector-steps", type=int, default=10_000_000)
    parser.add_argument("--single-steps", type=int, default=1_000_000)
    parser.add_argument("--mcap-files", type=int, default=10_000)
    parser.add_argument("--short", action="store_true", help="the CI version")
    parser.add_argument("--max-growth", type=float, default=0.05)
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    if args.short:
        args.vector_steps, args.single_steps, args.mcap_files = 200_000, 20_000, 500
    scaffolding.register_envs()
    phases = [
        soak("vector", args.vector_steps, vector),
        soak("single", args.single_steps, single),
        soak("mcap", args.mcap_files, mcap),
    ]
    if args.json:
        print(json.dumps(phases, indent=1))
    else:
        print(
            f"{'phase':<8} {'units':>10} {'seconds':>9} {'RSS start':>10} {'RSS end':>9} growth"
        )
        for p in phases:
            print(
                f"{p['phase']:<8} {p['units']:>10} {p['seconds']:>9.1f} "
                f"{p['rss_start_mib']:>7.1f} MiB {p['rss_end_mib']:>5.1f} MiB "
                f"{100 * p['growth']:+.2f} %"
            )
    failed = [p["phase"] for p in phases if p["growth"] > args.max_growth]
    if failed:
        print(
            f"RSS grew by more than {100 * args.max_growth:.0f} % in: {failed}",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
