"""The tables' executor on the local backend: results in plan order whatever the backend's
order, one stored record per finished run, ``--resume`` running only what is missing, a
failed run that stops no other, and a resume that refuses another table's records."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("tqdm")

from scaffolding import _cli
from scaffolding.experiments import _executor


@dataclass
class Square:
    """The arguments of a toy run."""

    x: int
    fail: bool = False
    missing: str | None = None
    logdir: str | None = None


def square(args: Square) -> dict[str, Any]:
    if args.fail:
        raise RuntimeError(f"run {args.x} broke")
    if args.missing is not None:
        Path(args.missing).read_text()
    return {"y": args.x * args.x, "wall_seconds": 0.0}


def plan(*xs: int, failing: int | None = None) -> list[_executor.Run[Square]]:
    return [_executor.Run(f"x{x}", f"x = {x}", Square(x, fail=x == failing)) for x in xs]


def never(args: Square) -> dict[str, Any]:
    raise AssertionError("a finished run ran again")


def describe(result: dict[str, Any]) -> str:
    return f"y {result['y']}"


def quiet(**flags: Any) -> _executor.ExecutionArgs:
    return _executor.ExecutionArgs(progress=False, **flags)


@pytest.mark.parametrize("jobs", [1, 2])
def test_results_come_in_plan_order_and_are_stored(tmp_path: Path, jobs: int) -> None:
    results = _executor.execute(
        square, plan(3, 1, 2), quiet(jobs=jobs), out=tmp_path, describe=describe
    )
    assert [r["y"] for r in results] == [9, 1, 4]
    record = json.loads((tmp_path / "runs" / "x3.json").read_text())
    args = {"x": 3, "fail": False, "missing": None, "logdir": None}
    assert record == {"args": args, "result": {"y": 9, "wall_seconds": 0.0}}


def test_resume_runs_only_the_missing_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _executor.execute(square, plan(1, 2), quiet(), out=tmp_path, describe=describe)
    calls: list[int] = []

    def counted(args: Square) -> dict[str, Any]:
        calls.append(args.x)
        return square(args)

    results = _executor.execute(
        counted, plan(1, 2, 3), quiet(resume=True), out=tmp_path, describe=describe
    )
    assert calls == [3]
    assert [r["y"] for r in results] == [1, 4, 9]
    assert "resumed: 2 of 3 runs already finished" in capsys.readouterr().err


@dataclass
class Checkpointed:
    """The arguments of a toy run of an agent that checkpoints."""

    x: int
    resume: bool = False


def test_resume_continues_the_runs_under_way_and_stores_their_planned_arguments(
    tmp_path: Path,
) -> None:
    runs = [_executor.Run(f"x{x}", f"x = {x}", Checkpointed(x)) for x in (1, 2)]
    told: dict[int, bool] = {}

    def train(args: Checkpointed) -> dict[str, Any]:
        told[args.x] = args.resume
        return {"y": args.x}

    _executor.execute(train, runs[:1], quiet(), out=tmp_path, describe=describe)
    assert told == {1: False}
    _executor.execute(train, runs, quiet(resume=True), out=tmp_path, describe=describe)
    assert told == {1: False, 2: True}
    record = json.loads((tmp_path / "runs" / "x2.json").read_text())
    assert record["args"] == {"x": 2, "resume": False}
    # The records match the plan: a third resume finds both finished.
    results = _executor.execute(train, runs, quiet(resume=True), out=tmp_path, describe=describe)
    assert [r["y"] for r in results] == [1, 2]


def test_a_failed_run_stops_no_other_and_is_named(tmp_path: Path) -> None:
    with pytest.raises(_executor.RunsFailed) as failed:
        _executor.execute(
            square, plan(1, 2, 3, failing=2), quiet(), out=tmp_path, describe=describe
        )
    message = str(failed.value)
    assert message.startswith("1 of 3 runs failed: x = 2 (x2): run 2 broke")
    assert str(tmp_path / "runs") in message
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["x1.json", "x3.json"]
    assert issubclass(_executor.RunsFailed, _cli.Failure)


@pytest.mark.parametrize("jobs", [1, 2])
def test_bad_input_stops_the_table_as_it_would_a_run(tmp_path: Path, jobs: int) -> None:
    bad = _executor.Run("bad", "bad", Square(2, missing=str(tmp_path / "none")))
    with pytest.raises(FileNotFoundError):
        _executor.execute(
            square, [*plan(1), bad, *plan(3)], quiet(jobs=jobs), out=tmp_path, describe=describe
        )
    if jobs == 1:
        assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["x1.json"]


def test_resume_refuses_the_records_of_other_settings(tmp_path: Path) -> None:
    _executor.execute(square, plan(1), quiet(), out=tmp_path, describe=describe)
    other = [_executor.Run("x1", "x = 1", Square(1, fail=True))]
    with pytest.raises(_cli.UsageError, match=r"other settings \(fail\)"):
        _executor.execute(square, other, quiet(resume=True), out=tmp_path, describe=describe)


def test_a_moved_table_directory_resumes_with_its_finished_runs(tmp_path: Path) -> None:
    def placed(out: Path) -> list[_executor.Run[Square]]:
        return [_executor.Run("x1", "x = 1", Square(1, logdir=str(out / "x1")))]

    _executor.execute(
        square, placed(tmp_path / "a"), quiet(), out=tmp_path / "a", describe=describe
    )
    (tmp_path / "a").rename(tmp_path / "b")

    moved = placed(tmp_path / "b")
    results = _executor.execute(
        never, moved, quiet(resume=True), out=tmp_path / "b", describe=describe
    )
    assert results == [{"y": 1, "wall_seconds": 0.0}]


def test_a_record_from_before_an_argument_existed_reads_as_made_with_its_default(
    tmp_path: Path,
) -> None:
    _executor.execute(square, plan(1), quiet(), out=tmp_path, describe=describe)
    path = tmp_path / "runs" / "x1.json"
    record = json.loads(path.read_text())
    del record["args"]["missing"]
    path.write_text(json.dumps(record))
    results = _executor.execute(never, plan(1), quiet(resume=True), out=tmp_path, describe=describe)
    assert results == [{"y": 1, "wall_seconds": 0.0}]


def test_flags_that_do_not_fit_are_refused(tmp_path: Path) -> None:
    for flags, message in (
        ({"jobs": 0}, "--jobs must be at least 1"),
        ({"retries": -1}, "--retries must not be negative"),
        ({"ray": "auto", "jobs": 2}, "--jobs is for local runs"),
    ):
        with pytest.raises(_cli.UsageError, match=message):
            _executor.check(quiet(**flags), tmp_path, ("table.md",), force=False)
    with pytest.raises(_cli.UsageError, match="--resume needs --out"):
        _executor.check(quiet(resume=True), None, ("table.md",), force=False)
    (tmp_path / "runs").mkdir()
    with pytest.raises(_cli.UsageError, match="already holds runs"):
        _executor.check(quiet(), tmp_path, ("table.md",), force=False)
    _executor.check(quiet(resume=True), tmp_path, ("table.md",), force=False)


def test_keys_must_be_distinct() -> None:
    twice = [*plan(1), *plan(1)]
    with pytest.raises(ValueError, match="distinct keys"):
        _executor.execute(square, twice, quiet(), out=None, describe=describe)
