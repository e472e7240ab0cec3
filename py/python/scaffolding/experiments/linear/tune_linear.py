"""`scaffolding tune-linear`'s random search over Tab. B.1's ranges (App. B.1.2), run by run
through the executor (local processes) or trial by trial on Ray Tune.

    python -m scaffolding.experiments tune-linear --frame world --repr rbf --jobs 2 --out DIR
    python -m scaffolding.experiments tune-linear --frame world --repr rbf --ray auto --out DIR
    python -m scaffolding.experiments tune-linear ... --ray auto --out DIR --resume

The search is the Rust package's: its settings (``_native.TuneConfig``, whose defaults are
the flags'), its seeded draws, every run of a trial and the report, so every backend evaluates
the same parameter sets and writes the JSON of ``scaffolding tune-linear --out`` to
``DIR/tune-linear.json`` (``--preset DIR/tune-linear.json`` reads its best parameters).

Locally each run of each trial is a run of the executor, kept in ``DIR/runs``. With ``--ray``
each trial is a Ray Tune trial on one core that reports, and checkpoints, after each of its
runs; Tune keeps the search in ``DIR/tune`` (its ``storage_path``: on a cluster of several
machines, a directory every node sees), a trial whose worker died is started again from its
last checkpoint up to ``--retries`` times, and ``--resume`` restores the search
(``Tuner.restore``) and runs only what is missing.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from statistics import mean
from typing import Any, Literal

from scaffolding import _cli, _native
from scaffolding._common import atomic_write
from scaffolding.experiments import _executor
from scaffolding.experiments.linear import _rust_tables

#: The search's file in ``--out``.
REPORT = "tune-linear.json"
#: Ray Tune's ``storage_path`` in ``--out``, and the name of the search in it.
TUNE, EXPERIMENT = "tune", "search"
#: The settings of the search kept in Tune's storage, to resume only the same search.
SETTINGS = "settings.json"
#: The search's defaults, the Rust package's.
DEFAULTS = _native.TuneConfig().arguments()


@dataclass(kw_only=True)
class SearchArgs(_rust_tables.RunArgs):
    """The flags of `scaffolding tune-linear`, and how to run them."""

    scenario: str = DEFAULTS["scenario"]
    """scenario"""
    frame: str = DEFAULTS["frame"]
    """coordinate frame (action set)"""
    repr: Literal["fsr", "rbf"] = DEFAULTS["repr"]
    """state representation: fixed sparse (fsr) or Gaussian RBF features"""
    no_mask: bool = DEFAULTS["no_mask"]
    """let the learner choose among all actions, not only the valid ones A(s)"""
    contact_reward: bool = DEFAULTS["contact_reward"]
    """reward the first tool–target contact of an episode with 0.1 · r_goal"""
    noise_actions: Literal["all", "valid"] = DEFAULTS["noise_actions"]
    """what the action noise draws from: the whole action space, or the valid actions A(s)"""
    outside_max: float = DEFAULTS["outside_max"]
    """Extension-of-Reach targets start at most this far from O (at least 10.5)"""
    trials: int = DEFAULTS["trials"]
    """parameter sets drawn from Tab. B.1"""
    search_seed: int = DEFAULTS["search_seed"]
    """seed of the parameter draws"""
    start: str | None = DEFAULTS["start"]
    """also evaluate this preset (name or file) as trial 0"""
    boyan_clock: Literal["updates", "episodes", "rlpy"] = DEFAULTS["boyan_clock"]
    """what the Boyan decay's t counts in every trial"""
    trace: Literal["watkins", "rlpy"] = DEFAULTS["trace"]
    """the eligibility trace of every trial"""
    truncation: Literal["terminal", "bootstrap"] = DEFAULTS["truncation"]
    """the end of an episode cut by the step limit in every trial"""
    out: Path
    """directory for tune-linear.json and the runs (runs/, or Ray Tune's tune/)"""
    force: bool = False
    """replace the search an earlier command left in --out"""


@dataclass(frozen=True)
class TrialRun:
    """Run ``run`` of trial ``trial`` of the search ``spec``."""

    spec: _native.TuneConfig
    trial: int
    run: int


def train(args: TrialRun) -> dict[str, Any]:
    """One run of a trial, single-threaded, as `scaffolding tune-linear` runs it."""
    return args.spec.run(args.trial, args.run)


def spec(options: SearchArgs) -> _native.TuneConfig:
    """The search's settings, checked by the Rust package."""
    names = (
        "scenario", "frame", "repr", "no_mask", "contact_reward", "noise_actions",
        "outside_max", "trials", "search_seed", "start", "boyan_clock", "trace", "truncation",
    )  # fmt: skip
    return _native.TuneConfig(
        **{n: getattr(options, n) for n in names}, **_rust_tables.protocol(options)
    )


def _check(options: SearchArgs) -> str | None:
    if options.trials < 0:
        return "--trials must not be negative"
    return _rust_tables.below_one(options)


def _describe(result: dict[str, Any]) -> str:
    return f"R_global {result['r_global']:.2f}"


def _local(settings: _native.TuneConfig, trials: int, options: SearchArgs) -> list[list[Any]]:
    """Every run of every trial through the executor; the runs by trial."""
    n = options.runs
    plan = [
        _executor.Run(f"trial-{t:02d}-r{r}", f"trial {t}, run {r}", TrialRun(settings, t, r))
        for t in range(trials)
        for r in range(n)
    ]
    results = _executor.execute(train, plan, options, out=options.out, describe=_describe)
    return [results[t * n : (t + 1) * n] for t in range(trials)]


def tune_trial(config: dict[str, Any]) -> None:
    """A Ray Tune trial: the runs of trial ``config["trial"]`` of the search
    ``config["spec"]``, each reported with a checkpoint of the runs so far (``runs.json``), so
    a trial started again goes on after its last finished run."""
    from ray import tune

    settings: _native.TuneConfig = config["spec"]
    trial = config["trial"]
    runs: list[dict[str, Any]] = []
    checkpoint = tune.get_checkpoint()
    if checkpoint is not None:
        with checkpoint.as_directory() as directory:
            runs = json.loads((Path(directory) / "runs.json").read_text(encoding="utf-8"))
    for r in range(len(runs), settings.arguments()["runs"]):
        runs.append(settings.run(trial, r))
        with tempfile.TemporaryDirectory() as directory:
            (Path(directory) / "runs.json").write_text(json.dumps(runs), encoding="utf-8")
            scores = [run["r_global"] for run in runs]
            metrics = {"runs": len(runs), "r_global": scores[-1], "r_global_mean": mean(scores)}
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(directory))


def _on_ray_tune(settings: _native.TuneConfig, trials: int, options: SearchArgs) -> list[list[Any]]:
    """Every trial as a Ray Tune trial on the cluster at ``options.ray``; the runs by trial.
    Raises :class:`scaffolding.experiments._executor.RunsFailed` naming the trials that did
    not finish; the finished ones stay in Tune's storage for ``--resume``."""
    assert options.ray is not None
    storage = (options.out / TUNE).resolve()
    path = storage / EXPERIMENT
    resumed = options.resume and (path / SETTINGS).exists()
    arguments = json.loads(json.dumps(settings.arguments()))
    if resumed:
        stored = json.loads((path / SETTINGS).read_text(encoding="utf-8"))
        if stored != arguments:
            changed = sorted(k for k in stored | arguments if stored.get(k) != arguments.get(k))
            raise _cli.UsageError(
                f"--resume: {path} holds a search with other settings ({', '.join(changed)}); "
                "give its earlier flags, or --force to start afresh"
            )
    with _executor.ray_session(options.ray, extra="tune", threads=1):
        from ray import tune

        trainable = tune.with_resources(tune_trial, {"cpu": 1})
        if resumed and tune.Tuner.can_restore(path):
            print(f"resumed: the search in {path}", file=sys.stderr)
            tuner = tune.Tuner.restore(str(path), trainable, resume_errored=True)
        else:
            if path.exists():
                shutil.rmtree(path)  # --force (checked), or a search that never began
            path.mkdir(parents=True)
            with atomic_write(path / SETTINGS, "w") as f:
                f.write(json.dumps(arguments, indent=1) + "\n")
            tuner = tune.Tuner(
                trainable,
                param_space={"spec": settings, "trial": tune.grid_search(list(range(trials)))},
                run_config=tune.RunConfig(
                    name=EXPERIMENT,
                    storage_path=str(storage),
                    failure_config=tune.FailureConfig(max_failures=options.retries),
                    checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
                    callbacks=[_progress(tune, trials * options.runs, options.progress)],
                    verbose=0,
                ),
            )
        grid = tuner.fit()
    by_trial: dict[int, list[Any]] = {}
    failures = []
    for result in (grid[i] for i in range(len(grid))):
        assert result.config is not None  # every trial has its configuration
        trial = result.config["trial"]
        runs = []
        if result.checkpoint is not None:
            with result.checkpoint.as_directory() as directory:
                runs = json.loads((Path(directory) / "runs.json").read_text(encoding="utf-8"))
        if len(runs) == options.runs:
            by_trial[trial] = runs
        else:
            why = _cli.message(result.error) if result.error else "it did not finish"
            failures.append(f"trial {trial}: {len(runs)} of {options.runs} runs, {why}")
    if failures:
        raise _executor.RunsFailed(
            f"{len(failures)} of {trials} trials failed: {'; '.join(sorted(failures))}; the "
            f"finished runs are kept in {path} (--resume goes on from them)"
        )
    return [by_trial[t] for t in range(trials)]


def _progress(tune: Any, total: int, enabled: bool) -> Any:
    """A Tune callback that shows the search's runs on :func:`scaffolding._cli.progress`'s
    bar and writes a line per finished trial."""

    class Progress(tune.Callback):  # type: ignore[misc]
        def setup(self, **info: Any) -> None:
            self.bar = _cli.progress(total, "runs", enabled=enabled)

        def on_trial_result(self, iteration: int, trials: Any, trial: Any, result: Any) -> None:
            self.bar.update()

        def on_trial_complete(self, iteration: int, trials: Any, trial: Any, **info: Any) -> None:
            result, number = trial.last_result, trial.config["trial"]
            if "r_global_mean" in result:
                line = f"trial {number}: R_global {result['r_global_mean']:.2f}"
                self.bar.write(f"{line} (mean of {result['runs']} runs)", file=sys.stderr)

        def on_experiment_end(self, trials: Any, **info: Any) -> None:
            self.bar.close()

    return Progress()


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the search."""
    args = list(sys.argv[1:] if argv is None else argv)
    module = "scaffolding.experiments tune-linear"
    options = _cli.parse(SearchArgs, args, module=module, doc=__doc__, check=_check)
    _executor.check(options, options.out, (REPORT, TUNE), force=options.force)
    settings = spec(options)
    trials = len(settings.trials())
    started = time.monotonic()
    backend = _local if options.ray is None else _on_ray_tune
    runs = backend(settings, trials, options)
    report = settings.report(runs, time.monotonic() - started)
    print(report.text, end="")
    with atomic_write(options.out / REPORT, "w") as f:
        f.write(report.json)
    print(f"wrote {options.out / REPORT}", file=sys.stderr)


if __name__ == "__main__":
    _cli.run(main)
