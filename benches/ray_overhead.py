"""The Ray backend's overhead: one FSR Table 10 of regular learning (``--runs`` runs of
``--steps`` steps) through the local backend (``--jobs CPUS``) and through a loopback Ray
cluster of ``CPUS`` CPUs, on the same machine in the same run, ``--repeats`` times each in
the order local, Ray, Ray, local, … (so that a machine that speeds up or slows down during the
run favours neither); prints every wall time, the ratio of the Ray total to the local total
(goal ≤ 1.15) and whether every table is the same.

    unshare -n sh -c 'ip link set lo up && exec .venv/bin/python benches/ray_overhead.py'
    ... benches/ray_overhead.py --runs 20 --steps 500000 --json

It needs a private network namespace (a Ray head listens on every interface otherwise), the
``ray`` and ``torch`` extras, and a quiet machine: both backends use every CPU. The Ray time
includes connecting to the running cluster and starting its workers, not starting the head.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from scaffolding.experiments.linear import table_10

# The tests' loopback cluster: one definition for both.
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py" / "tests"))
import ray_loopback


def table(flags: list[str], out: Path) -> tuple[float, Any]:
    """Wall seconds of the table and its results without timings."""
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):  # the table's Markdown
        table_10.main([*flags, "--out", str(out)])
    wall = time.perf_counter() - start
    document = json.loads((out / "table-10-fsr.json").read_text())
    for row in document["results"]:
        for run in row["runs"]:
            run.pop("wall_seconds")
    return wall, [
        (r["r_global_mean"], [x for x in r["runs"]]) for r in document["results"]
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--runs", type=int, default=20, help="runs of the table (default 20)"
    )
    parser.add_argument(
        "--steps", type=int, default=500_000, help="steps per run (default 500000)"
    )
    parser.add_argument(
        "--repeats", type=int, default=2, help="tables per backend (default 2)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    flags = [
        "--runs",
        str(args.runs),
        "--steps",
        str(args.steps),
        "--strategies",
        "",
        "--no-progress",
    ]
    seconds: dict[str, list[float]] = {"local": [], "ray": []}
    tables = []
    with tempfile.TemporaryDirectory() as tmp, ray_loopback.cluster() as address:
        backends = {
            "local": ["--jobs", str(ray_loopback.CPUS)],
            "ray": ["--ray", address],
        }
        order = [
            ("local", "ray") if i % 2 == 0 else ("ray", "local")
            for i in range(args.repeats)
        ]
        for i, name in enumerate(n for pair in order for n in pair):
            wall, results = table([*flags, *backends[name]], Path(tmp, str(i)))
            seconds[name].append(round(wall, 2))
            tables.append(results)
    local, ray = sum(seconds["local"]), sum(seconds["ray"])
    result = {
        "runs": args.runs,
        "steps": args.steps,
        "cpus": ray_loopback.CPUS,
        "local_seconds": seconds["local"],
        "ray_seconds": seconds["ray"],
        "ratio": round(ray / local, 3),
        "same_results": all(t == tables[0] for t in tables),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{args.runs} runs × {args.steps} steps on {ray_loopback.CPUS} CPUs: local "
            f"{seconds['local']} s, Ray {seconds['ray']} s, ratio of the totals "
            f"{ray / local:.3f} (goal ≤ 1.15); same results: {result['same_results']}"
        )
    if not result["same_results"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
