"""Fault injection for any trainer with ``--logdir DIR`` and ``--resume``: a run killed with
SIGKILL (while it trains, or in the middle of a checkpoint write) and resumed ends with the
parameters of an uninterrupted run; a damaged checkpoint stops ``--resume`` with exit status 2
and a message naming the file.

A trainer is described once by a :class:`Trainer` (its module and a short command line);
``test_faults.py`` runs every check for each entry of its ``TRAINERS``.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

from scaffolding.agents.checkpoints import load_checkpoint

#: Runs a trainer module whose ``N``-th atomic write (``SCAFFOLDING_KILL_AT_WRITE``) kills the
#: process with SIGKILL after the first bytes of the new file.
_KILL_IN_WRITE = textwrap.dedent("""
    import contextlib, os, runpy, signal, sys
    import scaffolding._common as common

    real, calls, target = common.atomic_write, [0], int(os.environ["SCAFFOLDING_KILL_AT_WRITE"])

    class Dying:
        def __init__(self, f):
            self.f = f
        def write(self, data):
            self.f.write(data[:512])
            self.f.flush()
            os.kill(os.getpid(), signal.SIGKILL)
        def __getattr__(self, name):
            return getattr(self.f, name)

    @contextlib.contextmanager
    def dying_write(path, mode="wb"):
        calls[0] += 1
        with real(path, mode) as f:
            yield Dying(f) if calls[0] == target else f

    common.atomic_write = dying_write
    module = sys.argv[1]
    sys.argv = sys.argv[1:]
    runpy.run_module(module, run_name="__main__", alter_sys=True)
""")


@dataclass(frozen=True)
class Trainer:
    """A trainer's command line: ``python -m module *args --logdir DIR [--resume]``."""

    module: str
    args: tuple[str, ...]
    length: tuple[str, str]
    """the flag and value of a run that lasts some seconds and checkpoints every tenth of it"""
    short: str
    """the value of that flag for the shortest run that writes a checkpoint"""
    checkpoint: str = "checkpoint.pt"
    """the checkpoint's file name inside the logdir"""
    parameters: str = "model"
    """the checkpoint entry holding the trained parameters"""

    def command(
        self, logdir: Path, *, resume: bool = False, kill_at_write: int = 0, short: bool = False
    ) -> list[str]:
        """The command line; with ``kill_at_write`` the run dies in that atomic write, with
        ``short`` it is the shortest run that writes a checkpoint."""
        head = [sys.executable, "-m", self.module]
        if kill_at_write:
            head = [sys.executable, "-c", _KILL_IN_WRITE, self.module]
        flag, value = self.length
        length = [flag, self.short if short else value]
        resuming = ["--resume"] if resume else []
        return [*head, *self.args, *length, "--logdir", str(logdir), *resuming]


def _environment(kill_at_write: int = 0) -> dict[str, str]:
    env = dict(os.environ, SCAFFOLDING_KILL_AT_WRITE=str(kill_at_write))
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def run(
    trainer: Trainer, logdir: Path, *, resume: bool = False, short: bool = False
) -> subprocess.CompletedProcess[str]:
    """Runs the trainer to its end."""
    return subprocess.run(
        trainer.command(logdir, resume=resume, short=short),
        capture_output=True,
        text=True,
        timeout=600,
        env=_environment(),
    )


def parameters(trainer: Trainer, logdir: Path) -> dict[str, bytes]:
    """The trained parameters in ``logdir``'s checkpoint, as bytes."""
    state = load_checkpoint(logdir / trainer.checkpoint)
    return {name: t.numpy().tobytes() for name, t in state[trainer.parameters].items()}


def finish(trainer: Trainer, logdir: Path) -> None:
    """Resumes the run in ``logdir`` to its end."""
    done = run(trainer, logdir, resume=True)
    assert done.returncode == 0, done.stderr


def kill_while_training(trainer: Trainer, logdir: Path, rng: random.Random) -> None:
    """Starts (or resumes) a run, waits for its first checkpoint, kills it at a random moment
    after it and checks that it died by the signal."""
    checkpoint = logdir / trainer.checkpoint
    resume = checkpoint.exists()
    before = checkpoint.stat().st_mtime_ns if resume else 0
    with subprocess.Popen(
        trainer.command(logdir, resume=resume),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_environment(),
    ) as proc:
        deadline = time.monotonic() + 300
        while not (checkpoint.exists() and checkpoint.stat().st_mtime_ns != before):
            assert proc.poll() is None, "the trainer ended before its first checkpoint"
            assert time.monotonic() < deadline, "no checkpoint within 300 s"
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, 0.1))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before the kill; lengthen it"


def kill_in_write(trainer: Trainer, logdir: Path, write: int) -> None:
    """Runs (or resumes) the trainer until its ``write``-th atomic write, which dies half
    done."""
    resume = (logdir / trainer.checkpoint).exists()
    done = subprocess.run(
        trainer.command(logdir, resume=resume, kill_at_write=write),
        capture_output=True,
        text=True,
        timeout=600,
        env=_environment(write),
    )
    assert done.returncode == -signal.SIGKILL, done.stderr


def assert_resumes_like_an_uninterrupted_run(trainer: Trainer, tmp: Path, seed: int) -> None:
    """Kills a run while it trains, then in the first or second checkpoint write after it
    resumed, then again while it trains; resumes it each time and compares its final
    parameters with those of a run never interrupted. The trainer's command line must make
    a run that writes a checkpoint at least every tenth of its steps and lasts some seconds."""
    rng = random.Random(seed)
    whole, killed = tmp / "whole", tmp / "killed"
    done = run(trainer, whole)
    assert done.returncode == 0, done.stderr
    kill_while_training(trainer, killed, rng)
    kill_in_write(trainer, killed, rng.randint(1, 2))
    kill_while_training(trainer, killed, rng)
    finish(trainer, killed)
    assert parameters(trainer, killed) == parameters(trainer, whole)


def assert_damaged_checkpoints_are_refused(trainer: Trainer, tmp: Path) -> None:
    """A checkpoint cut short, overwritten in its middle or emptied makes ``--resume`` exit
    with status 2 and a one-line error naming the file, and leaves the file as it was. The
    checkpoint is that of the trainer's shortest run: the refusal happens before any step."""
    logdir = tmp / "run"
    done = run(trainer, logdir, short=True)
    assert done.returncode == 0, done.stderr
    path = logdir / trainer.checkpoint
    good = path.read_bytes()
    middle = len(good) // 2
    damages = {
        "truncated": good[:middle],
        "corrupted": good[:middle]
        + bytes(b ^ 0xFF for b in good[middle : middle + 64])
        + good[middle + 64 :],
        "empty": b"",
        "not a checkpoint": b"hello",
    }
    for what, damaged in damages.items():
        path.write_bytes(damaged)
        done = run(trainer, logdir, resume=True, short=True)
        assert done.returncode == 2, (what, done.returncode, done.stderr)
        assert str(path) in done.stderr and "Traceback" not in done.stderr, (what, done.stderr)
        assert path.read_bytes() == damaged, f"{what}: the damaged checkpoint was replaced"
