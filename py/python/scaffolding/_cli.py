"""What every ``python -m scaffolding.…`` command line shares: how it starts and fails, how it
checks its output paths, and how it shows progress.

An entry point is a ``main(argv)`` that parses its flags with tyro from a dataclass
(:func:`parse`, with :func:`description` as the help text's first paragraph) and ends its
module with::

    if __name__ == "__main__":
        _cli.run(main)

:func:`run` makes it behave like the Rust CLI: the package's own exceptions
(:class:`scaffolding.ScaffoldingError`), unreadable or unwritable files (``OSError``) and bad
flag values found after parsing (:class:`UsageError`) end the program with one line
``error: …`` on standard error and exit status 2; work that failed although its input was
good (:class:`Failure`: runs of a table that crashed) ends the same way with status 1.
``--debug`` (taken out of the arguments before ``main`` sees them) shows the traceback
instead. A closed standard output (``… | head``)
ends it quietly with status 141, as a shell reports a writer ended by ``SIGPIPE``; Ctrl-C with
status 130.

Outputs are checked before any computation starts: :func:`check_output` for a file,
:func:`check_output_dir` for a directory of results, :func:`check_logdir` for a run's logdir
(an existing checkpoint is only continued with ``--resume`` or replaced with ``--force``).

:func:`progress` is the one progress bar: tqdm on a terminal, a plain line every
:data:`PLAIN_INTERVAL` seconds when standard error is a file or a pipe (logs, CI).
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TextIO, TypeVar

from scaffolding._native import ScaffoldingError

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = [
    "PLAIN_INTERVAL",
    "Failure",
    "UsageError",
    "at_least_one",
    "check_logdir",
    "check_output",
    "check_output_dir",
    "description",
    "message",
    "parse",
    "plain",
    "progress",
    "run",
]

#: Seconds between two progress lines when standard error is not a terminal.
PLAIN_INTERVAL = 30.0

#: The exit status of a command line given bad input (the Rust CLI's, argparse's and tyro's).
USAGE_STATUS = 2
#: The exit status of a command line whose work failed (:class:`Failure`).
FAILURE_STATUS = 1


class UsageError(Exception):
    """A flag value that parsed but cannot be used (an output path that exists, a count of
    zero); :func:`run` reports it with exit status 2."""


class Failure(Exception):
    """Work that failed although its input was good (runs of a table that crashed, with what
    was kept); :func:`run` reports it in one line with exit status 1."""


def plain(text: str) -> str:
    """reStructuredText's inline markup as a terminal shows it: ````x```` as x,
    ``:class:`~a.b.C``` as C, ``:func:`a.b``` as a.b."""
    text = re.sub(r"``(.+?)``", r"\1", text, flags=re.DOTALL)
    return re.sub(r":[a-z]+:`(~?)([^`<]+?)(?: <[^`]+>)?`", _role_text, text)


def _role_text(match: re.Match[str]) -> str:
    """A role's target, its last component only after ``~``."""
    short, target = match.groups()
    return target.rsplit(".", 1)[-1] if short else target


def description(doc: str | None) -> str:
    """A command line's help text: the first paragraph of its module's docstring (in
    :func:`plain` text) and how to see tracebacks."""
    first = plain((doc or "").strip().split("\n\n")[0])
    return (
        f"{first}\n\nErrors are one line on standard error (exit status 2); "
        "--debug shows the traceback."
    )


_Flags = TypeVar("_Flags")


def parse(
    flags: type[_Flags],
    argv: Sequence[str] | None,
    *,
    module: str,
    doc: str | None,
    check: Callable[[_Flags], str | None],
) -> _Flags:
    """The flags of ``python -m module``, parsed by tyro from the dataclass ``flags``
    (``--help`` shows :func:`description` of ``doc`` and each field's docstring and default);
    what ``check`` finds wrong with them raises :class:`UsageError`."""
    import tyro

    parsed = tyro.cli(flags, args=argv, prog=f"python -m {module}", description=description(doc))
    problem = check(parsed)
    if problem:
        raise UsageError(problem)
    return parsed


def run(main: Callable[[list[str]], object], argv: Sequence[str] | None = None) -> NoReturn:
    """Runs ``main`` on the command line's arguments (``sys.argv[1:]`` by default) and exits:
    0 on success, 2 with a one-line message for bad input, 1 for a :class:`Failure` (see the
    module's docstring), 141 on a closed standard output, 130 on Ctrl-C. ``--debug`` re-raises
    with the traceback."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    try:
        main(args)
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader is gone: discard what is still buffered so that the exit is quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(141)
    except KeyboardInterrupt:
        if debug:
            raise
        print("interrupted", file=sys.stderr)
        sys.exit(130)
    except (ScaffoldingError, OSError, UsageError) as e:
        if debug:
            raise
        print(f"error: {message(e)}", file=sys.stderr)
        sys.exit(USAGE_STATUS)
    except Failure as e:
        if debug:
            raise
        print(f"error: {message(e)}", file=sys.stderr)
        sys.exit(FAILURE_STATUS)
    sys.exit(0)


def message(error: BaseException) -> str:
    """One line: an ``OSError``'s strerror and file name, else the message."""
    if isinstance(error, OSError) and error.strerror and not isinstance(error, ScaffoldingError):
        where = f": {error.filename}" if error.filename is not None else ""
        text = f"{error.strerror}{where}"
    else:
        text = str(error) or type(error).__name__
    return " ".join(text.split())


def at_least_one(**counts: int) -> None:
    """Raises :class:`UsageError` for the first count below 1 (``--steps 0``), named as its
    flag."""
    for name, value in counts.items():
        if value < 1:
            raise UsageError(f"--{name.replace('_', '-')} must be at least 1, got {value}")


def _writable_directory(directory: Path, what: str) -> None:
    if not directory.is_dir():
        raise UsageError(f"{what}: the directory {str(directory)!r} does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise UsageError(f"{what}: the directory {str(directory)!r} is not writable")


def check_output(path: Path, suffixes: Iterable[str], *, force: bool, flag: str = "--out") -> None:
    """Refuses, with :class:`UsageError`, an output file whose directory does not exist or is
    not writable, whose suffix is not one of ``suffixes`` (``".png"``…) or that exists
    (without ``force``)."""
    allowed = tuple(suffixes)
    if path.suffix.lower() not in allowed:
        raise UsageError(f"{flag} {str(path)!r}: the file name must end in {' or '.join(allowed)}")
    _writable_directory(path.parent, f"{flag} {str(path)!r}")
    if path.is_dir():
        raise UsageError(f"{flag} {str(path)!r} is a directory")
    if path.exists() and not force:
        raise UsageError(f"{flag} {str(path)!r} exists; add --force to replace it")


def _directory_checked(directory: Path, flag: str) -> None:
    """An output directory is fine if it is a writable directory, or if its nearest existing
    ancestor is one: the run creates it with its parents, as cleanrl's and TensorBoard's do."""
    if directory.exists():
        if not directory.is_dir():
            raise UsageError(f"{flag} {str(directory)!r} is a file, not a directory")
        _writable_directory(directory, flag)
        return
    ancestor = next((p for p in directory.parents if p.exists()), Path("."))
    if not ancestor.is_dir():
        raise UsageError(f"{flag} {str(directory)!r}: {str(ancestor)!r} is a file, not a directory")
    _writable_directory(ancestor, f"{flag} {str(directory)!r}")


def check_output_dir(directory: Path, outputs: Iterable[str], *, force: bool) -> None:
    """Refuses, with :class:`UsageError`, a results directory (``--out DIR``) that is a file,
    that is neither writable nor creatable in a writable parent, or that holds one of the
    files ``outputs`` already (without ``force``)."""
    _directory_checked(directory, "--out")
    existing = [name for name in outputs if (directory / name).exists()]
    if existing and not force:
        raise UsageError(
            f"--out {str(directory)!r} already holds {', '.join(existing)}; "
            "add --force to replace them"
        )


def check_logdir(logdir: Path, outputs: Iterable[str], *, force: bool, resume: bool) -> None:
    """Refuses, with :class:`UsageError`, a run's ``--logdir`` that is a file, that is neither
    writable nor creatable, or that holds one of the run's files ``outputs`` (a checkpoint, a
    result) unless the run continues it (``resume``) or replaces it (``force``)."""
    _directory_checked(logdir, "--logdir")
    existing = [name for name in outputs if (logdir / name).exists()]
    if existing and not (force or resume):
        raise UsageError(
            f"--logdir {str(logdir)!r} already holds {', '.join(existing)}; add --resume to "
            "continue that run or --force to start afresh"
        )


class _Lines:
    """Standard error for a progress bar that is not on a terminal: each of tqdm's redraws
    (a carriage return and the status) becomes a line of its own, blank redraws vanish."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def write(self, text: str) -> None:
        for part in text.split("\r"):
            line = part.rstrip(" ")
            if line.strip("\n"):
                self._stream.write(line if line.endswith("\n") else line + "\n")

    def flush(self) -> None:
        self._stream.flush()


def progress(total: int, desc: str, *, enabled: bool = True, initial: int = 0) -> tqdm[Any]:
    """The progress bar of every command line, on standard error: tqdm's bar on a terminal;
    otherwise one plain line ``desc: n/total (p %) [elapsed<remaining, rate]`` at the start,
    every :data:`PLAIN_INTERVAL` seconds and at the end. ``enabled=False`` shows nothing.
    Needs tqdm (the ``torch`` extra)."""
    from tqdm import tqdm

    stderr = sys.stderr
    if not enabled or stderr.isatty():
        return tqdm(total=total, initial=initial, desc=desc, disable=not enabled, file=stderr)
    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        file=_Lines(stderr),
        mininterval=PLAIN_INTERVAL,
        maxinterval=PLAIN_INTERVAL,
        bar_format="{desc}: {n_fmt}/{total_fmt} ({percentage:.0f} %) "
        "[{elapsed}<{remaining}, {rate_fmt}{postfix}]",
    )
