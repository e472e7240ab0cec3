"""The HAM tables: repeated runs give the same numbers however many run at once; the thesis'
numbers stand only beside runs of its setup; one run has no standard error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("torch")

from scaffolding import ScaffoldingError, _cli, thesis
from scaffolding.experiments import _runs
from scaffolding.experiments.ham import table_12_1, table_c1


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
        results = json.loads((out / "results.json").read_text())
        runs = results["runs"]["2"]
        table = (out / "table.md").read_text()
        assert table.startswith("| glances | n | π_LSTM | π_rloc |\n")
        assert "| 2 | 2 | " in table and "(thesis)" not in table
        # 20 steps of the toy profiles are not the thesis' setup, and the note says where.
        assert results["thesis_differences"] == [
            "--steps 20 (thesis: 10000)",
            "--eval-batches 2 (thesis: 100)",
            "--dataset synthetic sensor, 6724 glances (thesis: floating sensor, 161604 glances)",
        ]
        assert "No thesis column: this run differs from the setup of the thesis' Tab. C.1" in table
        return [r["accuracy"] for policy in ("learned", "random") for r in runs[policy]]

    sequential = accuracies(1)
    assert len(sequential) == 4
    assert accuracies(2) == sequential


def test_the_thesis_columns_stand_only_beside_its_setup() -> None:
    ours = {"--steps": 10_000, "--eval-batches": 100, "--dataset": "arm sensor, 6724 glances"}
    assert _runs.setup_differences(thesis.TABLE_12_1_SETUP, ours) == []
    columns = [_runs.Column("dataset", [[0.8, 0.9], [0.95]], thesis.TABLE_12_1_DATASET)]
    same = _runs.results_table("glances", [1, 4], columns, [], "Tab. 12.1")
    assert same.splitlines() == [
        "| glances | n | dataset (ours) | dataset (thesis) |",
        "|---|---|---|---|",
        "| 1 | 2 | 0.850 ± 0.050 | 0.849 ± 0.001 |",
        "| 4 | 1 | 0.950 | — |",
    ]
    shorter = _runs.setup_differences(thesis.TABLE_12_1_SETUP, {**ours, "--steps": 500})
    assert shorter == ["--steps 500 (thesis: 10000)"]
    other = _runs.results_table("glances", [1, 4], columns, shorter, "Tab. 12.1")
    assert other.splitlines()[0] == "| glances | n | dataset |"
    assert "0.849" not in other
    assert other.splitlines()[-1] == (
        "No thesis column: this run differs from the setup of the thesis' Tab. 12.1 in "
        "--steps 500 (thesis: 10000)."
    )


def test_one_repeat_shows_n_and_no_standard_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["--dataset", "synthetic", "--steps", "10", "--repeats", "1", "--glances", "1"]
    argv += ["--eval-batches", "2", "--threads", "1", "--no-progress", "--out", str(tmp_path)]
    table_12_1.main(argv)
    rows = (tmp_path / "table.md").read_text().splitlines()
    assert rows[0] == "| glances | n | dataset | simulation |"
    assert rows[2].startswith("| 1 | 1 | ") and "±" not in rows[2]
    assert _runs.mean_sem([0.5]) == (0.5, None)
    capsys.readouterr()


def test_the_bootstrap_interval_of_a_ratio_holds_it_and_is_reproducible() -> None:
    assert _runs.ratio_interval([2.0, 2.0, 2.0], [1.0, 1.0]) == (2.0, 2.0, 2.0)
    regular, transfer = [60.0, 80.0, 100.0, 120.0, 140.0], [150.0, 160.0, 170.0, 180.0]
    ratio, low, high = _runs.ratio_interval(transfer, regular, seed=3)
    assert ratio == pytest.approx(165 / 100) and low < ratio < high
    assert (ratio, low, high) == _runs.ratio_interval(transfer, regular, seed=3)
    # Regular runs of a quarter of the spread, with the same mean: a narrower interval.
    _, narrow_low, narrow_high = _runs.ratio_interval(transfer, [90.0, 95, 100, 105, 110], seed=3)
    assert low < narrow_low < ratio < narrow_high < high
    with pytest.raises(ValueError, match="positive"):
        _runs.ratio_interval(transfer, [0.0, 10.0])


def test_an_error_below_the_last_digit_shows_one_significant_figure() -> None:
    assert _runs.cell([0.999, 0.9992, 0.9994]) == "0.999 ± 0.0001"
    assert _runs.cell([1.0, 1.0, 0.9997]) == "1.000 ± 0.0001"
    assert _runs.cell([1.0, 1.0, 0.99997]) == "1.000 ± 0.00001"
    assert _runs.cell([0.5, 0.5]) == "0.500 ± 0.000"
    assert _runs.cell([0.4, 0.6]) == "0.500 ± 0.100"


def test_the_linear_table_runs_run_by_run_and_resumes(tmp_path: Path) -> None:
    from scaffolding.experiments.linear import table_10

    flags = ["--runs", "2", "--steps", "1000", "--eval-points", "2", "--eval-episodes", "3"]
    flags += ["--n-source", "2", "--strategies", "strategy-1", "--no-progress"]
    table_10.main([*flags, "--out", str(tmp_path)])
    table = json.loads((tmp_path / "table-10-fsr.json").read_text())
    assert [r["curriculum"] and r["curriculum"]["strategy"] for r in table["results"]] == [
        None,
        "strategy-1",
    ]
    assert [r["protocol"]["runs"] for r in table["results"]] == [2, 2]
    assert "### FSR (Tab. 10.1)" in (tmp_path / "table-10-fsr.md").read_text()
    records = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert records == [f"{row}-r{r}.json" for row in ("regular", "strategy-1-2") for r in (0, 1)]
    # Resumed with every run finished, the table is the same and nothing runs again.
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").iterdir()}
    table_10.main([*flags, "--out", str(tmp_path), "--resume"])
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").iterdir()} == before
    again = json.loads((tmp_path / "table-10-fsr.json").read_text())
    assert [r["r_global_mean"] for r in again["results"]] == [
        r["r_global_mean"] for r in table["results"]
    ]
    with pytest.raises(_cli.UsageError, match="--n-source"):
        table_10.main([*flags, "--n-source", "0", "--out", str(tmp_path / "x")])


def test_table_9_runs_its_rows_and_ranking_through_the_executor(tmp_path: Path) -> None:
    from scaffolding.experiments.linear import table_9

    flags = ["--runs", "2", "--steps", "1000", "--eval-points", "2", "--eval-episodes", "3"]
    flags += ["--frames", "world,target-tool-goal", "--reprs", "fsr", "--mi-repeats", "2"]
    flags += ["--mi-samples", "1000", "--mi-transitions", "2000", "--no-progress"]
    table_9.main([*flags, "--jobs", "2", "--out", str(tmp_path)])
    table = json.loads((tmp_path / "table-9.json").read_text())
    assert [r["frame"] for r in table["results"]] == ["world", "target-tool-goal"]
    assert {r["frame"] for r in table["ranking"]["results"]} >= {"world", "target-tool-goal"}
    assert "### FSR (Tab. 9.1)" in (tmp_path / "table-9.md").read_text()
    records = sorted(p.stem for p in (tmp_path / "runs").iterdir())
    rows = [f"fsr-{frame}-r{r}" for frame in ("target-tool-goal", "world") for r in (0, 1)]
    assert records == [*rows, "ranking"]


def test_the_search_runs_run_by_run_and_its_best_parameters_are_a_preset(tmp_path: Path) -> None:
    from scaffolding import linear
    from scaffolding.experiments.linear import tune_linear

    flags = ["--runs", "2", "--steps", "1000", "--eval-points", "2", "--eval-episodes", "3"]
    flags += ["--trials", "2", "--start", "tuned", "--no-progress"]
    tune_linear.main([*flags, "--jobs", "2", "--out", str(tmp_path)])
    search = json.loads((tmp_path / tune_linear.REPORT).read_text())
    assert len(search["trials"]) == 3 and search["search"]["start"] == search["trials"][0]["params"]
    assert search["best"] == max(search["trials"], key=lambda t: t["r_global_mean"])
    records = sorted(p.stem for p in (tmp_path / "runs").iterdir())
    assert records == [f"trial-{t:02d}-r{r}" for t in range(3) for r in (0, 1)]
    report = linear.train(preset=str(tmp_path / tune_linear.REPORT), steps=1000, eval_points=1)
    assert report["params"] == search["best"]["params"]
    with pytest.raises(ScaffoldingError, match="at least one trial"):
        tune_linear.main([*flags, "--trials", "0", "--start", "None", "--out", str(tmp_path / "x")])
    with pytest.raises(_cli.UsageError, match=r"already holds tune-linear\.json"):
        tune_linear.main([*flags, "--out", str(tmp_path)])
