"""The package's command lines: one-line errors with exit status 2 (``--debug`` for the
traceback), a quiet end on a closed pipe, output paths checked before any work, refused zero
counts, defaults in every help text, plain progress lines off a terminal."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import scaffolding
from scaffolding import _cli

pytest.importorskip("torch")

ENTRY_POINTS = [
    "scaffolding.agents.ham",
    "scaffolding.experiments.ham.table_12_1",
    "scaffolding.experiments.ham.table_c1",
    "scaffolding.plots",
    "scaffolding.bench",
]


def cli(*argv: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python -m`` with ``argv``, its output captured."""
    return subprocess.run(
        [sys.executable, "-m", *argv],
        capture_output=True,
        text=True,
        check=False,
        timeout=timeout,
    )


def refused(result: subprocess.CompletedProcess[str], first_line: str) -> None:
    """Exit status 2, one line on standard error that starts with ``first_line``."""
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(first_line), result.stderr
    assert "Traceback" not in result.stderr


def test_run_turns_the_packages_errors_into_one_line_and_status_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    def fails(args: list[str]) -> None:
        raise scaffolding.InvalidConfigError("bad value\nwith detail")

    with pytest.raises(SystemExit) as exit:
        _cli.run(fails, [])
    assert exit.value.code == 2
    assert capsys.readouterr().err == "error: bad value with detail\n"

    def unreadable(args: list[str]) -> None:
        Path("/nonexistent/file.json").read_text()

    with pytest.raises(SystemExit) as exit:
        _cli.run(unreadable, [])
    assert exit.value.code == 2
    assert capsys.readouterr().err == "error: No such file or directory: /nonexistent/file.json\n"
    # --debug is taken out of the arguments and shows the exception itself.
    seen: list[list[str]] = []
    with pytest.raises(scaffolding.InvalidConfigError):
        _cli.run(lambda args: (seen.append(args), fails(args)), ["--steps", "3", "--debug"])
    assert seen == [["--steps", "3"]]
    # Anything else is a bug and keeps its traceback.
    with pytest.raises(ZeroDivisionError):
        _cli.run(lambda args: 1 / 0, [])


def test_a_closed_pipe_ends_quietly_with_status_141() -> None:
    code = (
        "from scaffolding import _cli\n"
        "def main(args):\n"
        "    for _ in range(10**6):\n"
        "        print('line of output')\n"
        "_cli.run(main)\n"
    )
    with subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.read(100)
        proc.stdout.close()
        stderr = proc.stderr.read()
        assert proc.wait(timeout=60) == 141
    assert stderr == b""


#: Every ``python -m`` command line of the package.
COMMANDS = [
    *ENTRY_POINTS,
    "scaffolding.experiments",
    "scaffolding.agents.dqn",
    "scaffolding.agents.raa3c",
    *(
        f"scaffolding.experiments.{name}"
        for name in (
            "linear.table_9",
            "linear.table_10",
            "linear.tune_linear",
            "dqn.table_10_3",
            "table_10_3",
            "raa3c.table_11_1",
            "raa3c.fig_11_5",
        )
    ),
]


@pytest.mark.parametrize("module", COMMANDS)
def test_help_is_plain_text(module: str) -> None:
    """No reStructuredText markup (````x````, ``:class:`…```) reaches a terminal."""
    shown = cli(module, "--help")
    assert shown.returncode == 0, shown.stderr
    markup = re.findall(r"``|:[a-z]+:`", shown.stdout)
    assert not markup, shown.stdout


@pytest.mark.parametrize("module", ENTRY_POINTS)
def test_every_help_shows_the_defaults_and_debug(module: str) -> None:
    shown = cli(module, "--help")
    assert shown.returncode == 0, shown.stderr
    assert "--debug" in shown.stdout
    assert "(default:" in shown.stdout


def test_ham_reports_bad_datasets_in_one_line(tmp_path: Path) -> None:
    from mcap.writer import Writer

    refused(cli("scaffolding.agents.ham", "--dataset", str(tmp_path / "x.mcap")), "error: ")
    episodes = tmp_path / "episodes.mcap"
    with episodes.open("wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema("scaffolding.WorldStep", "jsonschema", b"{}")
        channel = writer.register_channel("/world/step", "json", schema)
        writer.add_message(channel, log_time=0, data=b"{}", publish_time=0)
        writer.finish()
    refused(
        cli("scaffolding.agents.ham", "--dataset", str(episodes)),
        f"error: {episodes} is a recording of world episodes, not a tactile glance dataset",
    )
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip")
    refused(cli("scaffolding.agents.ham", "--dataset", str(broken)), f"error: {broken}")
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    refused(cli("scaffolding.agents.ham", "--dataset", str(corrupt)), f"error: {corrupt}: ")
    # The traceback on request.
    debug = cli("scaffolding.agents.ham", "--dataset", str(episodes), "--debug")
    assert debug.returncode == 1 and "Traceback" in debug.stderr
    assert "NoGlancesError" in debug.stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["scaffolding.agents.ham", "--steps", "0"], "error: --steps must be at least 1"),
        (["scaffolding.agents.ham", "--glances", "0"], "error: --glances must be at least 1"),
        (
            ["scaffolding.experiments.ham.table_12_1", "--repeats", "0"],
            "error: --repeats must be at least 1",
        ),
        (
            ["scaffolding.experiments.ham.table_c1", "--steps", "0"],
            "error: --steps must be at least 1",
        ),
        (
            ["scaffolding.experiments.ham.table_c1", "--jobs", "0"],
            "error: --jobs must be at least 1",
        ),
        (["scaffolding.bench", "--steps", "0"], "error: --steps must be at least 1"),
        (["scaffolding.bench", "--repeat", "0"], "error: --repeat must be at least 1"),
    ],
)
def test_zero_counts_are_refused(argv: list[str], message: str) -> None:
    refused(cli(*argv), message)


def test_one_entry_point_runs_every_table_by_name() -> None:
    shown = cli("scaffolding.experiments", "table-c1", "--help")
    assert shown.returncode == 0, shown.stderr
    for flag in ("--jobs", "--ray", "--retries", "--resume", "(default: 3)"):
        assert flag in shown.stdout
    listed = cli("scaffolding.experiments", "--help")
    assert listed.returncode == 0 and "table-12-1" in listed.stdout
    refused(cli("scaffolding.experiments", "table-9-9"), "error: unknown table 'table-9-9'")
    refused(cli("scaffolding.experiments"), "error: name a table")
    refused(
        cli("scaffolding.experiments", "table-c1", "--ray", "auto", "--jobs", "2"), "error: --jobs"
    )


def test_table_outputs_are_checked_before_any_run(tmp_path: Path) -> None:
    table = "scaffolding.experiments.ham.table_12_1"
    a_file = tmp_path / "file"
    a_file.write_text("keep")
    refused(cli(table, "--out", str(a_file / "missing" / "dir")), "error: --out")
    refused(cli(table, "--out", str(a_file)), "error: --out")
    done = tmp_path / "done"
    done.mkdir()
    (done / "results.json").write_text("earlier")
    result = cli(table, "--out", str(done))
    refused(result, "error: --out")
    assert "--force" in result.stderr
    assert (done / "results.json").read_text() == "earlier"
    assert a_file.read_text() == "keep"


def test_ham_logdir_with_a_run_needs_resume_or_force(tmp_path: Path) -> None:
    run = ["scaffolding.agents.ham", "--steps", "4", "--eval-batches", "1", "--threads", "1"]
    logdir = tmp_path / "run"
    first = cli(*run, "--no-progress", "--logdir", str(logdir))
    assert first.returncode == 0, first.stderr
    result = (logdir / "result.json").read_bytes()
    again = cli(*run, "--no-progress", "--logdir", str(logdir))
    refused(again, "error: --logdir")
    assert "--resume" in again.stderr and "--force" in again.stderr
    assert (logdir / "result.json").read_bytes() == result
    resumed = cli(*run, "--no-progress", "--logdir", str(logdir), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads(resumed.stdout)["steps"] == 4
    refused(cli(*run, "--logdir", str(logdir / "result.json" / "x")), "error: --logdir")


def test_a_run_directory_is_created_with_its_parents(tmp_path: Path) -> None:
    """As cleanrl's and TensorBoard's: ``--logdir runs/ham`` in a fresh checkout just works."""
    run = ["scaffolding.agents.ham", "--steps", "2", "--eval-batches", "1", "--threads", "1"]
    logdir = tmp_path / "runs" / "nested" / "ham"
    done = cli(*run, "--no-progress", "--logdir", str(logdir))
    assert done.returncode == 0, done.stderr
    assert (logdir / "result.json").is_file()


def test_plot_outputs_are_checked(tmp_path: Path) -> None:
    data = tmp_path / "results.json"
    run = {"curve": [{"step": 0, "accuracy": 0.2}, {"step": 10, "accuracy": 0.9}]}
    data.write_text(json.dumps({"dataset": "synthetic", "runs": {"1": [run]}}))
    refused(cli("scaffolding.plots", str(data), "--out", str(tmp_path / "x.jpg")), "error: --out")
    refused(
        cli("scaffolding.plots", str(data), "--out", str(tmp_path / "no" / "x.png")),
        "error: --out",
    )
    out = tmp_path / "x.png"
    out.write_bytes(b"earlier")
    refused(cli("scaffolding.plots", str(data), "--out", str(out)), "error: --out")
    assert out.read_bytes() == b"earlier"
    forced = cli("scaffolding.plots", str(data), "--out", str(out), "--force")
    assert forced.returncode == 0, forced.stderr
    assert out.read_bytes()[:4] == b"\x89PNG"
    refused(
        cli("scaffolding.plots", str(tmp_path / "none.json"), "--out", str(tmp_path / "y.png")),
        "error: ",
    )


def test_progress_off_a_terminal_is_plain_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    with _cli.progress(5, "runs") as bar:
        for _ in range(5):
            bar.update()
        bar.write("a message", file=sys.stderr)
    text = stderr.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert lines[0].startswith("runs: 0/5 (0 %)")
    assert "a message" in lines
    assert lines[-1].startswith("runs: 5/5 (100 %)")
    assert all(line.strip() for line in lines)
    # Disabled: nothing at all.
    stderr.truncate(0)
    with _cli.progress(5, "runs", enabled=False) as bar:
        bar.update(5)
    assert stderr.getvalue() == ""


@pytest.mark.parametrize(
    "run",
    [
        ["scaffolding.agents.ham", "--steps", "2", "--eval-batches", "1", "--threads", "1"],
        [
            "scaffolding.agents.dqn",
            "--steps",
            "60",
            "--learning-starts",
            "20",
            "--hidden",
            "8",
            "--eval-points",
            "1",
            "--eval-episodes",
            "1",
        ],
    ],
)
def test_agents_take_a_device(run: list[str]) -> None:
    """``--device auto|cpu|cuda`` as Stable-Baselines3's agents take it; ``auto`` is the CPU
    where torch sees no GPU, and ``cuda`` there is a one-line error."""
    import torch

    done = cli(*run, "--device", "cpu", "--no-progress")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1])["device"] == "cpu"
    if not torch.cuda.is_available():
        refused(cli(*run, "--device", "cuda", "--no-progress"), "error: --device cuda: ")


def test_plain_drops_the_markup_and_keeps_the_words() -> None:
    text = "``result.json``, :class:`~scaffolding.curriculum.SkillTransfer`, :func:`a.b`"
    assert _cli.plain(text) == "result.json, SkillTransfer, a.b"
    assert _cli.plain(":mod:`the plots <scaffolding.plots>`") == "the plots"
