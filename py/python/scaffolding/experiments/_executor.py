"""The executor of the experiment tables: a table is a list of independent runs (a
:class:`Run`: a key, a label and the arguments of an agent's ``train``) and an aggregation of
their results; :func:`execute` runs them and returns the results in plan order.

Backends (:class:`ExecutionArgs`): local processes, ``--jobs`` at a time (the default), or a
Ray cluster (``--ray ADDRESS``, ``--ray auto`` for ``RAY_ADDRESS`` or a running local
cluster), one Ray task per run. Every run seeds its own random streams, so the results do not
depend on the backend, on ``--jobs`` or on the order runs finish in.

With ``--out``, each run's result is written to ``runs/KEY.json`` (with the run's arguments)
as soon as it finishes; ``--resume`` keeps the results an interrupted table left there and
runs only the rest, continuing a run it left under way from the checkpoint in the run's logdir
where the agent writes one (its arguments have ``resume``; it continues bit for bit). A table's
directory may be moved, and the ``runs/`` of tables of the same settings merged. A run
that fails (an exception, or on Ray a worker that died more often than ``--retries``) does not
stop the others: when every run has ended, :class:`RunsFailed` names the failed runs and the
finished ones stay on disk. Bad input found by a run (a :class:`scaffolding.ScaffoldingError`,
an ``OSError``, a usage error) stops the table at once, with the finished runs kept, as it
would stop a single run.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import json
import logging
import multiprocessing
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from scaffolding import _cli
from scaffolding._common import atomic_write
from scaffolding._native import ScaffoldingError

A = TypeVar("A")
Result = dict[str, Any]

#: The directory of the per-run results inside a table's ``--out``.
RUNS = "runs"


@dataclass(kw_only=True)
class ExecutionArgs:
    """How a table runs its runs (every table's flags take these)."""

    jobs: int = 1
    """runs at once on this machine, each in its own process"""
    ray: str | None = None
    """run on the Ray cluster at HOST:PORT instead (auto: RAY_ADDRESS or this machine's)"""
    retries: int = 3
    """on Ray, times a run is started again after its worker process died"""
    resume: bool = False
    """keep the runs an interrupted table finished in --out, run only the rest, and
    continue those it left under way from their checkpoints"""
    progress: bool = True
    """show a progress bar over the runs on standard error"""


def check(options: ExecutionArgs, out: Path | None, outputs: Sequence[str], *, force: bool) -> None:
    """Refuses, with :class:`scaffolding._cli.UsageError`, execution flags that do not fit
    together and an ``--out`` that cannot take the table's ``outputs`` and runs (one that holds
    an earlier table's, unless it is resumed or ``force`` replaces it)."""
    if options.jobs < 1:
        raise _cli.UsageError("--jobs must be at least 1")
    if options.retries < 0:
        raise _cli.UsageError("--retries must not be negative")
    if options.ray is not None and options.jobs != 1:
        raise _cli.UsageError("--jobs is for local runs; on Ray every run is a task of its own")
    if out is None:
        if options.resume:
            raise _cli.UsageError("--resume needs --out")
        return
    _cli.check_output_dir(out, (*outputs, RUNS), force=force or options.resume)


@dataclass(frozen=True)
class Run(Generic[A]):
    """One run of a table: ``train(args)`` on ``cpus`` cores."""

    key: str
    """its name, unique within the table: runs/KEY.json in --out"""
    label: str
    """how progress lines name it"""
    args: A
    """the dataclass of arguments of the agent's train"""
    cpus: int = 1
    """cores it uses (its Ray task's num_cpus and thread counts)"""


class RunsFailed(_cli.Failure):
    """Runs of a table failed; the others finished and their results are kept."""


def execute(
    train: Callable[[A], Result],
    plan: Sequence[Run[A]],
    options: ExecutionArgs,
    *,
    out: Path | None,
    describe: Callable[[Result], str],
) -> list[Result]:
    """``train(run.args)`` for every run of ``plan`` on the backend ``options`` names, with a
    progress bar over the runs and one line per finished run on standard error (``label:
    describe(result) (wall time)``); the results in plan order. Raises :class:`RunsFailed`
    after every run has ended if any failed."""
    keys = [r.key for r in plan]
    if len(set(keys)) != len(keys):
        raise ValueError("the runs of a table need distinct keys")
    store = None if out is None else _Store(out / RUNS)
    results: dict[str, Result] = {}
    if store is not None and options.resume:
        results = store.finished(plan)
    pending = [r for r in plan if r.key not in results]
    if options.resume:
        pending = [_continuing(r) for r in pending]
    planned = {r.key: r for r in plan}
    bar = _cli.progress(len(plan), "runs", enabled=options.progress, initial=len(results))
    if results:
        bar.write(f"resumed: {len(results)} of {len(plan)} runs already finished", file=sys.stderr)
    failures: list[str] = []
    backend = _ray_runs if options.ray is not None else _local_runs
    with bar:
        for run, outcome in backend(train, pending, options):
            if isinstance(outcome, _BAD_INPUT):
                # Every run would meet it: the table stops, as a single run would.
                raise outcome
            if isinstance(outcome, BaseException):
                failures.append(f"{run.label} ({run.key}): {_cli.message(outcome)}")
                bar.write(f"{run.label}: failed: {_cli.message(outcome)}", file=sys.stderr)
                continue
            if store is not None:
                store.save(planned[run.key], outcome)
            results[run.key] = outcome
            wall = outcome.get("wall_seconds")
            timing = "" if wall is None else f" ({wall:.0f} s)"
            bar.write(f"{run.label}: {describe(outcome)}{timing}", file=sys.stderr)
            bar.update()
    if failures:
        kept = "" if store is None else f"; the finished ones are kept in {store.directory}"
        raise RunsFailed(f"{len(failures)} of {len(plan)} runs failed: {'; '.join(failures)}{kept}")
    return [results[k] for k in keys]


Outcomes = Iterator[tuple[Run[A], Result | BaseException]]

#: What a run raises for bad input (a missing dataset, a refused value): not a failure of the
#: run but the command's, which stops the table with exit status 2.
_BAD_INPUT = (_cli.UsageError, ScaffoldingError, OSError)


def _local_runs(
    train: Callable[[A], Result], plan: Sequence[Run[A]], options: ExecutionArgs
) -> Outcomes[A]:
    """The runs in this process (``--jobs 1``) or in ``--jobs`` fresh processes, as they end."""
    if options.jobs <= 1:
        for run in plan:
            try:
                yield run, train(run.args)
            except Exception as e:
                yield run, e
        return
    # Fresh interpreters: a forked torch or rayon can deadlock on its thread pools.
    pool = ProcessPoolExecutor(options.jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(train, run.args): run for run in plan}
        while futures:
            done, _ = wait(futures, return_when=FIRST_COMPLETED)
            for future in done:
                run = futures.pop(future)
                error = future.exception()
                yield run, future.result() if error is None else error
    finally:
        # A table stopped early waits for the runs under way only.
        pool.shutdown(cancel_futures=True)


def _continuing(run: Run[A]) -> Run[A]:
    """``run``, told to continue from its logdir's checkpoint if its agent takes ``resume``
    (one that finds none starts afresh)."""
    if not hasattr(run.args, "resume"):
        return run
    args: Any = copy.copy(run.args)
    args.resume = True
    return dataclasses.replace(run, args=args)


def pinned_threads(cpus: int) -> dict[str, str]:
    """Thread counts of a run's libraries (OpenMP, MKL, our rayon pool)."""
    n = str(max(cpus, 1))
    return {"OMP_NUM_THREADS": n, "MKL_NUM_THREADS": n, "RAYON_NUM_THREADS": n}


@contextlib.contextmanager
def ray_session(address: str, *, extra: str = "ray", threads: int | None = None) -> Iterator[Any]:
    """The ``ray`` module, connected to the cluster at ``address`` (``auto``: ``RAY_ADDRESS``,
    else a cluster started on this machine with `ray start`) until the block ends. With
    ``threads``, every task of the session runs with that many library threads. A missing
    ``extra`` or cluster raises :class:`scaffolding._cli.UsageError`."""
    try:
        import ray
    except ImportError as e:
        raise _cli.UsageError(
            f"--ray needs the {extra} extra (pip install 'scaffolding[{extra}]'): {e}"
        ) from e
    runtime_env = None if threads is None else {"env_vars": pinned_threads(threads)}
    try:
        ray.init(
            address=address,
            logging_level=logging.WARNING,
            log_to_driver=False,
            runtime_env=runtime_env,
        )
    except ConnectionError as e:
        raise _cli.UsageError(f"--ray {address}: no Ray cluster there: {e}") from e
    try:
        yield ray
    finally:
        ray.shutdown()


def _ray_runs(
    train: Callable[[A], Result], plan: Sequence[Run[A]], options: ExecutionArgs
) -> Outcomes[A]:
    """One Ray task per run on the cluster at ``options.ray``, as they end. A task whose worker
    dies is retried ``options.retries`` times; a Python exception is not retried."""
    assert options.ray is not None
    with ray_session(options.ray) as ray:
        # A run that wants more cores than any node has (8 RAA3C workers on a 2-core node)
        # takes a whole node and oversubscribes it, rather than waiting for ever.
        nodes = ray.nodes()
        largest = max((n["Resources"].get("CPU", 0) for n in nodes if n["Alive"]), default=1)
        remote = ray.remote(train)
        tasks = {
            remote.options(
                num_cpus=min(max(run.cpus, 1), largest),
                max_retries=options.retries,
                retry_exceptions=False,
                name=f"scaffolding:{run.key}",
                runtime_env={"env_vars": pinned_threads(run.cpus)},
            ).remote(run.args): run
            for run in plan
        }
        while tasks:
            done, _ = ray.wait(list(tasks), num_returns=1)
            for ref in done:
                run = tasks.pop(ref)
                try:
                    yield run, ray.get(ref)
                except ray.exceptions.RayTaskError as e:
                    yield run, e.cause if isinstance(e.cause, BaseException) else e
                except ray.exceptions.RayError as e:
                    yield run, e


class _Store:
    """The per-run results of a table: ``DIRECTORY/KEY.json`` holds ``{"args": …, "result":
    …}``, written atomically when the run ends."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory

    def save(self, run: Run[Any], result: Result) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        record = {"args": _jsonable(run.args), "result": result}
        with atomic_write(self.directory / f"{run.key}.json", "w") as f:
            f.write(json.dumps(record, indent=1) + "\n")

    def finished(self, plan: Sequence[Run[Any]]) -> dict[str, Result]:
        """The stored results of the plan's runs. A record made with other arguments than
        its run's now (:func:`_changed`) raises :class:`scaffolding._cli.UsageError`:
        resuming would mix two tables."""
        results = {}
        for run in plan:
            path = self.directory / f"{run.key}.json"
            if not path.exists():
                continue
            try:
                record = json.loads(path.read_text(encoding="utf-8"))
                stored, result = record["args"], record["result"]
            except (ValueError, KeyError, TypeError) as e:
                raise _cli.UsageError(f"--resume: {path} is not a run's result: {e}") from e
            changed = _changed(stored, run.args)
            if changed:
                raise _cli.UsageError(
                    f"--resume: {path} was made with other settings ({', '.join(changed)}); "
                    "give the table's earlier flags, or --force to start afresh"
                )
            results[run.key] = result
        return results


def _changed(stored: dict[str, Any], args: Any) -> list[str]:
    """The arguments in which a stored record differs from ``args``. A record written before
    an argument existed was made with its default. The ``logdir`` follows ``--out``, so a
    table's directory still resumes when it was moved, or merged with another's."""
    planned = _jsonable(args)
    fields = dataclasses.fields(args)
    defaults = _as_json({f.name: f.default for f in fields if f.default is not dataclasses.MISSING})
    return sorted(
        k
        for k in stored | planned
        if k != "logdir" and stored.get(k, defaults.get(k)) != planned.get(k)
    )


def _jsonable(args: Any) -> dict[str, Any]:
    """A run's arguments as they are stored with its result: the settings objects of the
    extension (``_native.Table9Config``…) as their keyword arguments, what JSON cannot hold
    otherwise as its text."""
    return _as_json(dataclasses.asdict(args))


def _as_json(fields: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(fields, default=_plain))  # type: ignore[no-any-return]


def _plain(value: Any) -> Any:
    arguments = getattr(value, "arguments", None)
    return arguments() if callable(arguments) else str(value)
