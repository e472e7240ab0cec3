#!/usr/bin/env python3
"""Compare world2d's random-policy throughput with the same world written in Python on Box2D.

The acceptance criterion this measures (SPEC, world2d): "Speed (distance sensor, random
policy, one thread): at least 10x a straightforward Python implementation of the same world
on Box2D (pybox2d)". One run of this script

1. runs the Python/Box2D port in ``benches/box2d_world.py`` with the uniform random policy
   (whole episodes until at least ``--steps`` steps, seeded, distance sensor read after every
   step) and times it in-process;
2. runs ours through the CLI, ``scaffolding world rollout --threads 1 --json`` (the binary
   ``--binary``, built with ``cargo build --release`` if it is missing), whose own timer covers
   the same work: episode starts, steps, sensor reads;
3. repeats both ``--repeat`` times, alternating, and keeps each side's fastest run (seeded runs
   repeat exactly, so only the timing changes; the best of several damps interference from
   other work on the machine);
4. also times the Python port with the free-space shortcut that ``world2d`` uses (contact-free
   motions skip the engine), so the share of the speed-up that comes from the algorithm
   rather than the language is visible;
5. prints all steps per second, the ratios, and both worlds' success and contact rates, a
   sanity check that the two are the same world (they agree up to sampling noise; the random
   streams differ, so the numbers are not identical).

Setup and run (pybox2d ships wheels as the PyPI package ``box2d``)::

    python3 -m venv /tmp/venv-box2d && /tmp/venv-box2d/bin/pip install box2d
    /tmp/venv-box2d/bin/python benches/compare_box2d.py [--steps 20000] [--episodes 400] \\
        [--scenario extension-of-reach] [--frame target-tool-goal] [--binary PATH] \\
        [--repeat 3] [--json]

The binary is only built when missing: rebuild it (``cargo build --release``) after changing
the Rust code, or the numbers describe the old code.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

import Box2D

sys.path.insert(0, str(Path(__file__).resolve().parent))
from box2d_world import FRAMES, SCENARIOS, RolloutStats, random_rollout  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BINARY = ROOT / "target" / "release" / "scaffolding"


def rust_rollout(
    binary: Path, scenario: str, frame: str, episodes: int, seed: int
) -> dict[str, Any]:
    """Runs our random-policy rollout on one thread and returns its JSON summary."""
    if not binary.exists():
        if binary.resolve() != DEFAULT_BINARY.resolve():
            sys.exit(f"binary {binary} does not exist")
        print("building target/release/scaffolding (cargo build --release)…", file=sys.stderr)
        subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    command = [
        str(binary), "world", "rollout",
        "--scenario", scenario,
        "--frame", frame,
        "--episodes", str(episodes),
        "--seed", str(seed),
        "--threads", "1",
        "--json",
    ]  # fmt: skip
    out = subprocess.run(command, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    summary: dict[str, Any] = json.loads(out)
    return summary


def report(
    py: RolloutStats, py_fast: RolloutStats, rust: dict[str, Any], scenario: str, frame: str
) -> str:
    """A small table of the runs and the speed ratios."""
    ratio = rust["env_steps_per_s"] / py.env_steps_per_s
    rows = [
        ("", "Python/Box2D", "ours (1 thread)"),
        ("episodes", f"{py.episodes}", f"{rust['episodes']}"),
        ("steps", f"{py.steps}", f"{rust['steps']}"),
        ("wall seconds", f"{py.wall_seconds:.3f}", f"{rust['wall_seconds']:.3f}"),
        ("steps/s", f"{py.env_steps_per_s:,.0f}", f"{rust['env_steps_per_s']:,.0f}"),
        ("success rate", f"{py.success_rate:.3f}", f"{rust['success_rate']:.3f}"),
        ("contact rate", f"{py.contact_rate:.3f}", f"{rust['contact_rate']:.3f}"),
        ("mean ep. length", f"{py.mean_episode_length:.1f}", f"{rust['mean_episode_length']:.1f}"),
    ]
    lines = [
        f"random policy, distance sensor — scenario {scenario}, frame {frame}",
        f"Box2D {Box2D.__version__} (pybox2d), Python {platform.python_version()}",
    ]
    lines += [f"{a:<16}{b:>16}{c:>18}" for a, b, c in rows]
    lines.append(f"speed-up: {ratio:.1f}x (criterion: >= 10x)")
    fast_ratio = rust["env_steps_per_s"] / py_fast.env_steps_per_s
    lines.append(
        f"Python/Box2D with the free-space shortcut: {py_fast.env_steps_per_s:,.0f} steps/s "
        f"(success {py_fast.success_rate:.3f}, contact {py_fast.contact_rate:.3f}); "
        f"speed-up against it: {fast_ratio:.1f}x"
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--steps",
        type=int,
        default=20_000,
        help="Python/Box2D: at least this many steps (whole episodes)",
    )
    parser.add_argument("--episodes", type=int, default=400, help="ours: number of episodes")
    parser.add_argument("--scenario", default="extension-of-reach", choices=SCENARIOS)
    parser.add_argument("--frame", default="target-tool-goal", choices=FRAMES)
    parser.add_argument("--binary", type=Path, default=DEFAULT_BINARY, help="the scaffolding CLI")
    parser.add_argument(
        "--repeat", type=int, default=3, help="run both this often, report each one's fastest"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of both runs")
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object instead of a table"
    )
    args = parser.parse_args()

    # Seeded runs repeat exactly, so repeats change only the timing; keep each side's fastest.
    py_runs, py_fast_runs, rust_runs = [], [], []
    for _ in range(args.repeat):
        py_runs.append(random_rollout(args.scenario, args.frame, args.steps, args.seed))
        py_fast_runs.append(
            random_rollout(args.scenario, args.frame, args.steps, args.seed, shortcut=True)
        )
        rust_runs.append(
            rust_rollout(args.binary, args.scenario, args.frame, args.episodes, args.seed)
        )
    py = max(py_runs, key=lambda r: r.env_steps_per_s)
    py_fast = max(py_fast_runs, key=lambda r: r.env_steps_per_s)
    rust = max(rust_runs, key=lambda r: float(r["env_steps_per_s"]))
    if args.json:
        result = {
            "scenario": args.scenario,
            "frame": args.frame,
            "box2d_version": Box2D.__version__,
            "python": asdict(py),
            "python_with_shortcut": asdict(py_fast),
            "ours": rust,
            "speedup": rust["env_steps_per_s"] / py.env_steps_per_s,
            "speedup_vs_shortcut": rust["env_steps_per_s"] / py_fast.env_steps_per_s,
        }
        print(json.dumps(result, indent=2))
    else:
        print(report(py, py_fast, rust, args.scenario, args.frame))


if __name__ == "__main__":
    main()
