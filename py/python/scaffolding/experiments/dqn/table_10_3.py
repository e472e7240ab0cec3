"""Tab. 10.3 and Fig. 10.5: the deep Q-learner on Extension-of-Reach, learning from scratch and
through the four skill-transfer strategies, next to the thesis' numbers.

    python -m scaffolding.experiments table-10-3 --runs 5 --out DIR
    python -m scaffolding.experiments table-10-3 --rows all --runs 20 --jobs 2 --out DIR
    python -m scaffolding.experiments table-10-3 --rows regular,strategy-3/cos/100 --out DIR

A row is ``regular``, ``strategy-N/N_SOURCE`` (strategies 1 and 2) or
``strategy-N/METRIC/N_SOURCE`` (strategies 3 and 4, METRIC ``cos`` or ``pearson``). ``--rows
key`` (the default) is regular learning, every strategy at the thesis' best N_source and
Strategy 3 (cos) at N_source 5000; ``--rows all`` is every row of Tab. 10.3. Run ``r`` of every
row has the seed ``--seed + r``; the runs are independent processes (``--jobs`` at a time, one
torch thread each), so the table does not depend on ``--jobs``. R_global and the steps to 80 %
follow the linear learners' protocol (see :mod:`scaffolding.agents.dqn`). ``--preset`` is the
learner's (:data:`scaffolding.agents.dqn.PRESETS`): ``thesis`` (Alg. 5 as written, the default)
or ``tuned``; the table names it. With ``--out`` the
runs' directories, ``table.md``, ``results.json`` and ``curves.png`` (regular learning, the
fastest Strategy 1 row and the fastest row) are written there.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

from scaffolding import _cli, _native, thesis
from scaffolding.agents import dqn
from scaffolding.curriculum import METRICS, STRATEGIES
from scaffolding.experiments import _executor, _runs

Row = tuple[str, str | None, int]
"""(strategy or ``"none"``, metric of strategies 3 and 4 or ``None``, N_source)."""

KEY_ROWS = (
    "regular",
    "strategy-1/50",
    "strategy-2/100",
    "strategy-3/cos/100",
    "strategy-3/pearson/100",
    "strategy-4/cos/100",
    "strategy-4/pearson/25",
    "strategy-3/cos/5000",
)


@dataclass
class TableArgs(_executor.ExecutionArgs):
    """The arguments of the table."""

    rows: str = "key"
    """key, all or a comma-separated list of rows (see above)"""
    runs: int = 5
    """runs per row (thesis: 20)"""
    steps: int = 500_000
    """learning steps per run, source tasks included"""
    eval_points: int = 25
    """evaluation points per run"""
    eval_episodes: int = 100
    """greedy episodes per evaluation point"""
    cluster_samples: int = 10_000
    """source tasks sampled for the clustering of strategies 3 and 4"""
    seed: int = 9001
    """seed of the first run of every row (run r uses seed + r)"""
    preset: Literal["thesis", "tuned"] = "thesis"
    """the learner: thesis (Alg. 5 as written) or tuned (see scaffolding.agents.dqn)"""
    out: Path | None = None
    """directory for the runs, table.md, results.json and curves.png"""
    force: bool = False
    """replace the results of an earlier table in --out"""


#: The files of a table in ``--out`` (beside its runs' logdirs).
OUTPUTS = ("table.md", "results.json", "curves.png")


def row_name(row: Row) -> str:
    """The command-line name of a row."""
    strategy, metric, n_source = row
    if strategy == "none":
        return "regular"
    return "/".join([strategy, *([metric] if metric else []), str(n_source)])


def parse_row(name: str) -> Row:
    """A row from its name; ``ValueError`` with the accepted forms otherwise."""
    if name == "regular":
        return ("none", None, 0)
    parts = name.split("/")
    strategy = parts[0]
    needs_metric = strategy in ("strategy-3", "strategy-4")
    if strategy in STRATEGIES and len(parts) == (3 if needs_metric else 2):
        metric = parts[1] if needs_metric else None
        if (metric is None or metric in METRICS) and parts[-1].isdigit():
            return (strategy, metric, int(parts[-1]))
    raise ValueError(
        f"unknown row {name!r}: expected regular, strategy-1/N, strategy-2/N, "
        "strategy-3/cos|pearson/N or strategy-4/cos|pearson/N"
    )


def parse_rows(spec: str) -> list[Row]:
    """The rows of ``--rows``."""
    if spec == "key":
        return [parse_row(r) for r in KEY_ROWS]
    if spec == "all":
        return list(thesis.TABLE_10_3)
    return [parse_row(r.strip()) for r in spec.split(",")]


def check(options: TableArgs) -> str | None:
    """What is wrong with the options, or ``None``."""
    if options.runs < 1:
        return "--runs must be at least 1"
    try:
        parse_rows(options.rows)
    except ValueError as e:
        return str(e)
    return dqn.check_args(plan(options, parse_rows(options.rows)[:1])[0].args)


def plan(options: TableArgs, rows: Sequence[Row]) -> list[_executor.Run[dqn.Args]]:
    """The runs of every row, row by row."""
    return [_run(options, row, r) for row in rows for r in range(options.runs)]


def _run(options: TableArgs, row: Row, r: int) -> _executor.Run[dqn.Args]:
    key = f"{row_name(row).replace('/', '-')}-r{r}"
    return _executor.Run(
        key,
        f"{row_name(row)}, run {r}",
        dqn.Args(
            steps=options.steps,
            seed=options.seed + r,
            logdir=None if options.out is None else str(options.out / key),
            # parse_row has checked both names.
            curriculum=cast(dqn.Curriculum, row[0]),
            metric=cast(Literal["cos", "pearson"], row[1] or "cos"),
            n_source=row[2],
            cluster_samples=max(options.cluster_samples, row[2]),
            eval_points=options.eval_points,
            eval_episodes=options.eval_episodes,
            threads=1,
            progress=False,
            preset=options.preset,
        ),
    )


def summarise(options: TableArgs, row: Row, runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One row: the runs' mean curves ± SEM, R_global, steps to 80 % of the mean curve (the
    linear learners' reports have the same fields, which the figure reads)."""
    strategy, metric, n_source = row
    reward = np.array([[p["reward"] for p in r["curve"]] for r in runs])
    success = np.array([[p["success"] for p in r["curve"]] for r in runs])

    def sem(a: np.ndarray[Any, Any]) -> list[float]:
        s = a.std(axis=0, ddof=1) / np.sqrt(len(a)) if len(a) > 1 else 0.0 * a[0]
        return [float(v) for v in s]

    threshold = dqn.Args().success_threshold
    _, steps_to_threshold = _native.score_curve(
        steps=options.steps,
        eval_points=options.eval_points,
        reward=reward.mean(axis=0).tolist(),
        success=success.mean(axis=0).tolist(),
        success_threshold=threshold,
    )
    r_mean, r_sem = _runs.mean_sem([r["r_global"] for r in runs])
    return {
        "repr": "dqn",
        "row": row_name(row),
        "curriculum": None
        if strategy == "none"
        else {"strategy": strategy, "similarity": metric, "n_source": n_source},
        "protocol": {
            "preset": options.preset,
            "steps": options.steps,
            "eval_points": options.eval_points,
            "eval_episodes": options.eval_episodes,
            "runs": len(runs),
            "success_threshold": threshold,
            "seed": options.seed,
        },
        "eval_steps": [p["step"] for p in runs[0]["curve"]],
        "reward_mean": reward.mean(axis=0).tolist(),
        "reward_sem": sem(reward),
        "success_mean": success.mean(axis=0).tolist(),
        "success_sem": sem(success),
        "r_global_mean": r_mean,
        "r_global_sem": r_sem,
        "steps_to_threshold": steps_to_threshold,
        "runs_reaching_threshold": sum(r["steps_to_threshold"] is not None for r in runs),
        "final_success_rate": float(success[:, -1].mean()),
        "source_steps_mean": float(np.mean([r["source_steps"] for r in runs])),
        "runs": list(runs),
    }


def best_transfer_ratio(summaries: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """R_global of the best transfer row over regular learning's, with the 95 % percentile
    bootstrap interval over the runs of both (``None`` without both kinds of row, or where a
    regular run's R_global is not positive)."""
    regular = [s for s in summaries if s["curriculum"] is None]
    transfer = [s for s in summaries if s["curriculum"] is not None]
    if not (regular and transfer) or min(r["r_global"] for r in regular[0]["runs"]) <= 0:
        return None
    best = max(transfer, key=lambda s: s["r_global_mean"])
    ratio, low, high = _runs.ratio_interval(
        [r["r_global"] for r in best["runs"]], [r["r_global"] for r in regular[0]["runs"]]
    )
    reference = thesis.TABLE_10_3.get(parse_row(best["row"]))
    thesis_ratio = (
        None if reference is None else reference[0] / thesis.TABLE_10_3[parse_row("regular")][0]
    )
    return {"row": best["row"], "ratio": ratio, "low": low, "high": high, "thesis": thesis_ratio}


def _steps(steps: int | None) -> str:
    return "–" if steps is None else f"≈ {round(steps / 1000)}k"


def markdown(
    summaries: Sequence[dict[str, Any]], options: TableArgs, wall: float, argv: Sequence[str]
) -> str:
    """The table beside the thesis' values, with its legend and command."""
    rows = []
    for s in summaries:
        c = s["curriculum"]
        key: Row = (
            ("none", None, 0) if c is None else (c["strategy"], c["similarity"], c["n_source"])
        )
        ours = f"{s['r_global_mean']:.2f} ± {s['r_global_sem']:.2f}"
        ref = thesis.TABLE_10_3.get(key)
        rows.append(
            [
                "regular learning" if c is None else f"Strategy {c['strategy'][-1]}",
                (c["similarity"] or "") if c else "",
                str(key[2]),
                ours,
                _steps(s["steps_to_threshold"]),
                f"{s['runs_reaching_threshold']}/{s['protocol']['runs']}",
                f"{s['final_success_rate']:.2f}",
                f"{s['source_steps_mean']:.0f}",
                "—" if ref is None else f"{ref[0]:.2f} ± {ref[1]:.2f}",
                "—" if ref is None else _steps(None if ref[2] is None else ref[2] * 1000),
            ]
        )
    header = [
        "scheme",
        "metric",
        "N_source",
        "R_global (ours)",
        "steps to 80 % (ours)",
        "runs ≥ 80 %",
        "final success",
        "source steps",
        "thesis R_global",
        "thesis steps to 80 %",
    ]
    runs = summaries[0]["protocol"]["runs"] if summaries else options.runs
    legend = (
        f"R_global = Σ of ⟨R⟩ over {options.eval_points} evaluation points "
        f"({options.eval_episodes} greedy Extension-of-Reach episodes each) during "
        f"{options.steps} learning steps, source-task steps included; mean ± standard error "
        f"over {runs} runs (seeds {options.seed}…{options.seed + runs - 1}); thesis: 20 runs. "
        f"The learner: the {options.preset!r} preset of scaffolding.agents.dqn "
        f"({', '.join(f'{k} {v}' for k, v in dqn.PRESETS[options.preset].items())}). "
        "Steps to 80 %: first evaluation point where the mean success rate reaches 0.8. "
        f"Source steps: mean learning steps spent on source tasks. Wall time {wall:.0f} s"
        + (" (not counting the runs --resume kept)." if options.resume else ".")
    )
    best = best_transfer_ratio(summaries)
    if best is not None:
        legend += (
            f"\n\nBest transfer row ({best['row']}) against regular learning: "
            f"{best['ratio']:.2f}× in R_global, 95 % bootstrap interval "
            f"{best['low']:.2f}–{best['high']:.2f} (10 000 resamples of each row's runs)"
            + ("." if best["thesis"] is None else f"; thesis, the same row: {best['thesis']:.2f}×.")
        )
    command = "python -m scaffolding.experiments table-10-3 " + " ".join(argv)
    return (
        "### DQN (Tab. 10.3)\n\n"
        + _runs.markdown(header, rows)
        + f"\n{legend}\n\nProduced by:\n\n```\n{command.strip()}\n```\n"
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    args = list(sys.argv[1:] if argv is None else argv)
    module = "scaffolding.experiments table-10-3"
    options = _cli.parse(TableArgs, args, module=module, doc=__doc__, check=check)
    _executor.check(options, options.out, OUTPUTS, force=options.force)
    started = time.monotonic()
    rows = parse_rows(options.rows)
    results = _executor.execute(
        dqn.train,
        plan(options, rows),
        options,
        out=options.out,
        describe=lambda r: (
            f"R_global {r['r_global']:.2f}, final success {r['final_success_rate']:.2f}"
        ),
    )
    n = options.runs
    summaries = [
        summarise(options, row, results[i * n : (i + 1) * n]) for i, row in enumerate(rows)
    ]
    wall = time.monotonic() - started
    doc = {
        "repr": "dqn",
        "rows_planned": len(rows),
        "results": summaries,
        "best_transfer_ratio": best_transfer_ratio(summaries),
        "wall_seconds": wall,
    }
    _runs.write_outputs(options.out, markdown(summaries, options, wall, args), doc)
    if options.out is not None:
        from scaffolding import plots

        try:
            plots.save(plots.table10_figure(doc), options.out / "curves.png")
        except ImportError as e:
            print(f"{e}: no plot", file=sys.stderr)


if __name__ == "__main__":
    _cli.run(main)
