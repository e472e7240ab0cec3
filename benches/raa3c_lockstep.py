"""The RAA3C's two modes of its workers side by side: asynchronous (one spawned process per
worker, today's and the thesis' interleaving) against lockstep (one process, one snapshot,
batched passes), in one run on the same machine.

    python benches/raa3c_lockstep.py [--workers 8] [--glimpses 6] [--episodes 3] [--repeat 1]
        [--device cpu] [--json]

Each measurement is one training run, ``python -m scaffolding.agents.raa3c --mode M
--workers W --glimpses S --episodes E`` in a process of its own (Tab. B.10's network, the
same seed, so the same start tasks and random streams in both modes: with α0 = 10⁻⁵ the few
updates of a short run leave the drawn actions, and so the environment steps, the same or
nearly so; both counts are printed). The rate is the run's ``env_steps_per_second``: its
environment steps over its training time, from the workers' start (the asynchronous
workers' interpreters starting up included) to their end; the evaluation before and after is
not in it. With ``--repeat N`` the modes alternate (async, lockstep, lockstep, async, …) so
that a drifting machine load weighs on both alike; the figures are the sums of steps over the
sums of seconds. Prints both rates and their ratio (lockstep over async). Say what else ran
on the machine when you quote a figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from typing import Any


def measure(mode: str, args: argparse.Namespace) -> dict[str, Any]:
    """One training run in its own process; its result."""
    command = [
        sys.executable,
        "-m",
        "scaffolding.agents.raa3c",
        "--mode",
        mode,
        "--workers",
        str(args.workers),
        "--glimpses",
        str(args.glimpses),
        "--episodes",
        str(args.episodes),
        "--device",
        args.device if mode == "lockstep" else "cpu",
        "--eval-points",
        "1",
        "--eval-episodes",
        "1",
        "--no-progress",
    ]
    env = dict(os.environ)
    env.pop("OMP_NUM_THREADS", None)  # each mode sizes its own threads
    done = subprocess.run(command, capture_output=True, text=True, check=True, env=env)
    result: dict[str, Any] = json.loads(done.stdout)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=8)
    parser.add_argument("--glimpses", type=int, default=6)
    parser.add_argument("--episodes", type=int, default=3, help="episodes of each worker")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--device", default="cpu", help="the lockstep run's --device")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    order = []
    for r in range(args.repeat):
        order += ["async", "lockstep"] if r % 2 == 0 else ["lockstep", "async"]
    totals = {m: {"env_steps": 0, "seconds": 0.0, "runs": []} for m in ("async", "lockstep")}
    for mode in order:
        result = measure(mode, args)
        t = totals[mode]
        t["env_steps"] += result["env_steps"]
        t["seconds"] += result["training_seconds"]
        t["runs"].append(round(result["env_steps_per_second"], 2))
        if not args.json:
            print(
                f"{mode:>8}: {result['env_steps']} env steps in {result['training_seconds']:.1f} s"
                f" = {result['env_steps_per_second']:.1f} env steps/s ({result['device']})",
                flush=True,
            )
    rates = {m: t["env_steps"] / t["seconds"] for m, t in totals.items()}
    ratio = rates["lockstep"] / rates["async"]
    if args.json:
        report = {
            "workers": args.workers,
            "glimpses": args.glimpses,
            "episodes": args.episodes,
            "cpus": os.cpu_count(),
            "rates": rates,
            "ratio": ratio,
            "runs": totals,
        }
        print(json.dumps(report))
        return
    print(
        f"async {rates['async']:.1f} env steps/s, lockstep {rates['lockstep']:.1f} env steps/s: "
        f"lockstep {ratio:.2f}× faster ({args.workers} workers, {args.glimpses} glimpses, "
        f"{args.episodes} episodes each, {os.cpu_count()} cores)"
    )


if __name__ == "__main__":
    main()
