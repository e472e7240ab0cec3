"""Tab. 9.1 under each reading: the figures of docs/results/rank-actions-readings.md from the
JSON outputs of its commands (`python3 docs/results/rank-actions-readings.py DIR PREFIX`, PREFIX `sel` or `eval`, prints them as JSON)."""

import itertools
import json
import math
import sys
from pathlib import Path

BOUND = math.log2(11)
THESIS = {  # Tab. 9.1: frame -> {K: (mean, sem, rank)}
    "target-tool-goal": {100: (1.736, 0.013, 1), 1000: (2.562, 0.123, 1)},
    "target-tool": {100: (1.691, 0.013, 2), 1000: (2.519, 0.123, 2)},
    "goal-tool": {100: (1.684, 0.011, 3), 1000: (2.514, 0.125, 3)},
    "tool-centroid": {100: (1.648, 0.011, 4), 1000: (2.504, 0.128, 6)},
    "tool-fixpoint": {100: (1.641, 0.012, 5), 1000: (2.507, 0.129, 4)},
    "world": {100: (1.623, 0.014, 6), 1000: (2.505, 0.130, 5)},
}


def figures(path: Path) -> dict:
    rows = json.loads(path.read_text())["results"]
    out = {"d": 0.0, "o": 0, "per_k": {}}
    sq = []
    for k in (100, 1000):
        at = {r["frame"]: r for r in rows if r["cells"] == k}
        for f, r in at.items():
            sq.append((r["mean"] - THESIS[f][k][0]) ** 2)
        o = sum(
            1
            for a, b in itertools.combinations(THESIS, 2)
            if (THESIS[a][k][2] - THESIS[b][k][2]) * (at[a]["rank"] - at[b]["rank"]) < 0
        )
        out["o"] += o
        ttg = at["target-tool-goal"]
        other = max((r for f, r in at.items() if f != "target-tool-goal"), key=lambda r: r["mean"])
        lead = (ttg["mean"] - other["mean"]) / math.hypot(ttg["sem"], other["sem"])
        visited = sum(sum(r["visited"]) / len(r["visited"]) for r in at.values()) / len(at)
        transitions = rows[0]["transitions"]
        out["per_k"][k] = {
            "means": {f: (r["mean"], r["sem"], r["rank"]) for f, r in at.items()},
            "ttg_first": ttg["rank"] == 1,
            "lead_se": lead,
            "fraction": ttg["mean"] / BOUND,
            "visited": visited,
            "visits_per_cell": transitions / visited,
        }
    out["d"] = math.sqrt(sum(sq) / len(sq))
    return out


if __name__ == "__main__":
    directory, prefix = Path(sys.argv[1]), sys.argv[2]
    result = {}
    for path in sorted(directory.glob(f"{prefix}-*.json")):
        result[path.stem[len(prefix) + 1 :]] = figures(path)
    json.dump(result, sys.stdout, indent=1)
