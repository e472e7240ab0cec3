"""The tables on a Ray cluster (the loopback cluster of :mod:`ray_loopback`): the same numbers
as the local backend's, a run whose worker is killed retried to the same result, a run out of
retries named in a non-zero exit with every finished run kept, and a driver killed mid-table
resumed without redoing its finished runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("ray")
pytest.importorskip("torch")

import ray_loopback
from scaffolding import _cli
from scaffolding.experiments.dqn import table_10_3
from scaffolding.experiments.ham import table_c1
from scaffolding.experiments.linear import table_10, tune_linear

#: One loopback cluster serves every test of this module, so they run in one test process.
pytestmark = pytest.mark.xdist_group("ray")

#: Tab. C.1 at a size that trains for a few seconds a run: four runs, two of them slow.
HAM = [
    "--dataset", "synthetic", "--steps", "300", "--repeats", "2", "--glances", "2",
    "--eval-every", "100", "--eval-batches", "2", "--threads", "1", "--no-progress",
]  # fmt: skip
#: The run of :data:`HAM` that the fault tests kill.
VICTIM = "tableC.1-learned-g2-r0"

#: What differs between two runs of the same table: how long they took.
TIMING = {"wall_seconds", "steps_per_second", "env_steps_per_second", "run_wall_seconds_mean"}


def untimed(value: Any) -> Any:
    """``value`` without its timings, to compare every other number."""
    if isinstance(value, dict):
        return {k: untimed(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [untimed(v) for v in value]
    return value


def results(out: Path, name: str = "results.json") -> Any:
    """A table's results without timings, its output directory written as ``OUT``."""
    text = (out / name).read_text().replace(str(out), "OUT")
    return untimed(json.loads(text))


@pytest.fixture(scope="module")
def address() -> Iterator[str]:
    if not ray_loopback.isolated():
        reason = "the Ray tests need a private network namespace: run pytest under unshare -n"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    with ray_loopback.cluster() as address:
        yield address


@pytest.fixture(scope="module")
def local_ham(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("local")
    table_c1.main([*HAM, "--jobs", "2", "--out", str(out)])
    return results(out)


def kill_first_attempt(key: str, killed: list[int]) -> threading.Thread:
    """A thread that SIGKILLs the first worker process found running the run ``key``."""

    def watch() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            for pid in ray_loopback.worker_pids(f"scaffolding:{key}"):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.02)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_a_ham_table_on_ray_equals_the_local_one(
    address: str, local_ham: Any, tmp_path: Path
) -> None:
    table_c1.main([*HAM, "--ray", address, "--out", str(tmp_path)])
    assert results(tmp_path) == local_ham
    assert len(list((tmp_path / "runs").glob("*.json"))) == 4


def test_a_linear_table_on_ray_equals_the_local_one(address: str, tmp_path: Path) -> None:
    """Table 10 (FSR), three rows of three runs: the Rust table's plan, runs and report."""
    linear = [
        "--runs", "3", "--steps", "3000", "--eval-points", "3", "--eval-episodes", "5",
        "--n-source", "3", "--strategies", "strategy-2,strategy-4", "--metrics", "cos",
        "--cluster-samples", "300", "--no-progress",
    ]  # fmt: skip
    table_10.main([*linear, "--jobs", "2", "--out", str(tmp_path / "local")])
    table_10.main([*linear, "--ray", address, "--out", str(tmp_path / "ray")])
    local = results(tmp_path / "local", "table-10-fsr.json")
    assert len(local["results"]) == 3 and all(len(r["runs"]) == 3 for r in local["results"])
    assert results(tmp_path / "ray", "table-10-fsr.json") == local


def test_a_dqn_table_on_ray_equals_the_local_one(address: str, tmp_path: Path) -> None:
    dqn = [
        "--rows", "regular,strategy-2/3", "--runs", "2", "--steps", "600", "--eval-points", "2",
        "--eval-episodes", "3", "--cluster-samples", "200", "--no-progress",
    ]  # fmt: skip
    table_10_3.main([*dqn, "--jobs", "2", "--out", str(tmp_path / "local")])
    table_10_3.main([*dqn, "--ray", address, "--out", str(tmp_path / "ray")])
    assert results(tmp_path / "ray") == results(tmp_path / "local")


def test_a_run_whose_worker_is_killed_is_retried_to_the_same_result(
    address: str, local_ham: Any, tmp_path: Path
) -> None:
    killed: list[int] = []
    watcher = kill_first_attempt(VICTIM, killed)
    table_c1.main([*HAM, "--ray", address, "--out", str(tmp_path)])
    watcher.join()
    assert len(killed) == 1
    assert results(tmp_path) == local_ham


def test_a_run_out_of_retries_fails_the_table_and_keeps_the_rest(
    address: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    killed: list[int] = []
    watcher = kill_first_attempt(VICTIM, killed)
    with pytest.raises(SystemExit) as exit:
        _cli.run(table_c1.main, [*HAM, "--ray", address, "--retries", "0", "--out", str(tmp_path)])
    watcher.join()
    assert killed and exit.value.code == 1
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith("error: 1 of 4 runs failed: ") and f"({VICTIM})" in error
    kept = sorted(p.stem for p in (tmp_path / "runs").glob("*.json"))
    assert len(kept) == 3 and VICTIM not in kept
    assert not (tmp_path / "results.json").exists()


def test_a_killed_driver_resumes_without_redoing_finished_runs(
    address: str, local_ham: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    command = [sys.executable, "-m", "scaffolding.experiments", "table-c1", *HAM]
    driver = subprocess.Popen([*command, "--ray", address, "--out", str(tmp_path)])
    records = tmp_path / "runs"
    deadline = time.monotonic() + 120
    while not list(records.glob("*.json")) and time.monotonic() < deadline:
        time.sleep(0.02)
    driver.kill()
    driver.wait()
    finished = {p: p.stat().st_mtime_ns for p in records.glob("*.json")}
    assert 1 <= len(finished) < 4, "the driver was not killed mid-table"
    table_c1.main([*HAM, "--ray", address, "--out", str(tmp_path), "--resume"])
    assert f"resumed: {len(finished)} of 4 runs already finished" in capsys.readouterr().err
    assert {p: p.stat().st_mtime_ns for p in finished} == finished
    assert results(tmp_path) == local_ham


#: A `tune-linear` search of four trials of three runs, each run about a second long.
SEARCH = [
    "--runs", "3", "--steps", "20000", "--eval-points", "3", "--eval-episodes", "5",
    "--trials", "3", "--start", "tuned", "--search-seed", "4", "--no-progress",
]  # fmt: skip


@pytest.fixture(scope="module")
def local_search(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("search")
    tune_linear.main([*SEARCH, "--jobs", "2", "--out", str(out)])
    return results(out, tune_linear.REPORT)


def tune_reports(out: Path) -> dict[str, list[dict[str, Any]]]:
    """What every Tune trial of the search in ``out`` reported so far, by trial directory."""
    trials = out / tune_linear.TUNE / tune_linear.EXPERIMENT
    reports = {}
    for result in trials.glob("*/result.json"):
        lines = result.read_text(encoding="utf-8").splitlines()
        reports[result.parent.name] = [json.loads(line) for line in lines if line.strip()]
    return reports


def test_a_search_on_ray_tune_equals_the_local_one(
    address: str, local_search: Any, tmp_path: Path
) -> None:
    tune_linear.main([*SEARCH, "--ray", address, "--out", str(tmp_path)])
    assert results(tmp_path, tune_linear.REPORT) == local_search
    assert len(local_search["trials"]) == 4
    reports = tune_reports(tmp_path)
    assert len(reports) == 4 and all([r["runs"] for r in t] == [1, 2, 3] for t in reports.values())


def test_a_tune_trial_whose_worker_is_killed_goes_on_from_its_checkpoint(
    address: str, local_search: Any, tmp_path: Path
) -> None:
    killed: list[int] = []

    def kill_after_first_run() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            for reports in tune_reports(tmp_path).values():
                if reports and reports[-1]["runs"] == 1:
                    os.kill(reports[-1]["pid"], signal.SIGKILL)
                    killed.append(reports[-1]["pid"])
                    return
            time.sleep(0.02)

    watcher = threading.Thread(target=kill_after_first_run, daemon=True)
    watcher.start()
    tune_linear.main([*SEARCH, "--ray", address, "--out", str(tmp_path)])
    watcher.join()
    assert len(killed) == 1
    assert results(tmp_path, tune_linear.REPORT) == local_search
    (victim,) = [t for t in tune_reports(tmp_path).values() if t[0]["pid"] == killed[0]]
    # Run 0 was not made again: the new worker reported runs 2 and 3 only.
    assert [r["runs"] for r in victim] == [1, 2, 3] and victim[1]["pid"] != killed[0]


def test_a_search_whose_driver_is_killed_resumes_on_ray_tune(
    address: str, local_search: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    command = [sys.executable, "-m", "scaffolding.experiments", "tune-linear", *SEARCH]
    driver = subprocess.Popen([*command, "--ray", address, "--out", str(tmp_path)])
    deadline = time.monotonic() + 120

    def finished() -> dict[str, list[dict[str, Any]]]:
        return {k: t for k, t in tune_reports(tmp_path).items() if t and t[-1]["runs"] == 3}

    while not finished() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)  # Tune saves the search's state when a trial ends
    driver.kill()
    driver.wait()
    before = finished()
    assert 1 <= len(before) < 4, "the driver was not killed mid-search"
    tune_linear.main([*SEARCH, "--ray", address, "--out", str(tmp_path), "--resume"])
    assert "resumed: the search in " in capsys.readouterr().err
    assert results(tmp_path, tune_linear.REPORT) == local_search
    after = tune_reports(tmp_path)
    assert {k: after[k] for k in before} == before, "a finished trial ran again"
    assert len(after) == 4


def test_a_search_resumed_with_other_settings_is_refused(address: str, tmp_path: Path) -> None:
    small = [*SEARCH, "--steps", "3000", "--trials", "1"]
    tune_linear.main([*small, "--ray", address, "--out", str(tmp_path)])
    with pytest.raises(_cli.UsageError, match=r"other settings \(trials\)"):
        tune_linear.main(
            [*small, "--trials", "2", "--ray", address, "--out", str(tmp_path), "--resume"]
        )
