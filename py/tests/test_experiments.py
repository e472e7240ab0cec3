"""The HAM tables: repeated runs give the same numbers however many run at once."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("torch")

from scaffolding.experiments import _runs, table_c1


def test_table_flags_take_comma_separated_glance_counts() -> None:
    def parse(*argv: str) -> _runs.TableArgs:
        return _runs.parse_table_args(argv, "table", None, (1, 6))

    assert parse().glances == (1, 6)
    args = parse("--glances", "2,3", "--out", "runs", "--jobs", "2")
    assert (args.glances, args.out, args.jobs) == ((2, 3), Path("runs"), 2)
    for bad in ("0,1", "2,x", ""):
        with pytest.raises(SystemExit):
            parse("--glances", bad)


def test_table_results_do_not_depend_on_jobs(tmp_path: Path) -> None:
    def accuracies(jobs: int) -> list[float]:
        out = tmp_path / f"jobs{jobs}"
        table_c1.main(
            [
                "--dataset",
                "synthetic",
                "--steps",
                "20",
                "--repeats",
                "2",
                "--glances",
                "2",
                "--eval-every",
                "10",
                "--eval-batches",
                "2",
                "--threads",
                "1",
                "--jobs",
                str(jobs),
                "--out",
                str(out),
            ]
        )
        runs = json.loads((out / "results.json").read_text())["runs"]["2"]
        assert (out / "table.md").read_text().startswith("| glances |")
        return [r["accuracy"] for policy in ("learned", "random") for r in runs[policy]]

    sequential = accuracies(1)
    assert len(sequential) == 4
    assert accuracies(2) == sequential
