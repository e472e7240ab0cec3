"""Every figure of the project, drawn with matplotlib from the JSON files that hold its data.

    python -m scaffolding.plots report.json --out curve.png
    python -m scaffolding.plots docs/results/table-9.json --repr fsr --out table-9-fsr.png
    python -m scaffolding.plots docs/results/table-10-fsr.json --out table-10-fsr.png
    python -m scaffolding.plots DIR/results.json --out DIR/accuracy.png

What a file holds is read from its content:

* a ``scaffolding train-linear --json`` report: its learning curves;
* ``table-9.json`` (``scaffolding experiment table-9``; Fig. 9.2/9.3): one curve per frame,
  one row of panels per representation (``--repr`` keeps one);
* ``table-10-*.json`` (``scaffolding experiment table-10``; Fig. 10.3/10.4) and the DQN's
  ``results.json`` (``python -m scaffolding.experiments table-10-3``; Fig. 10.5): regular
  learning, the fastest Strategy 1 row and the fastest row overall, as the thesis selects them,
  or every row (``--rows all``);
* a HAM ``results.json`` (``python -m scaffolding.experiments table-12-1`` or ``table-c1``;
  Fig. 12.5): accuracy per glance count (and policy) beside the thesis' final accuracy, when
  the runs had the thesis' setup (the file's ``thesis_differences`` is empty).
* an RAA3C ``results.json`` (``python -m scaffolding.experiments table-11-1``, ``fig-11-5``,
  ``fig-11-6``; Fig. 11.3–11.6): ⟨R⟩ over the training episodes per cell;
* one run's ``result.json`` (``--logdir`` of ``python -m scaffolding.agents.dqn``, ``ham`` or
  ``raa3c``): its evaluation curve;
* ``curve.csv`` (``scaffolding train-linear --logdir``): its learning curves;
* a ``scaffolding rank-actions --format json`` ranking: ⟨M⟩ of each frame against K.

A linear learner's figure has two panels over learning steps: ⟨R⟩ and the success rate with
the protocol's threshold (80 %), mean ± standard error over runs. Importing this module does
not import matplotlib (the ``torch`` and ``test`` extras install it); drawing does.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
import tyro

from scaffolding import _cli, thesis
from scaffolding._common import atomic_write

#: The image formats ``--out`` takes, by suffix.
FORMATS = (".png", ".svg", ".pdf")

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure

STEPS = "learning steps"
RETURN = "⟨R⟩ (mean return of a greedy episode)"
SUCCESS = "success rate (fraction of greedy episodes)"


@dataclass(frozen=True)
class Curve:
    """One line with its standard-error band."""

    label: str
    steps: list[float]
    mean: list[float]
    sem: list[float]
    #: The thesis' value for this curve, drawn as a dashed line in its colour.
    reference: float | None = None


@dataclass(frozen=True)
class Panel:
    """One set of axes."""

    title: str
    xlabel: str
    ylabel: str
    curves: list[Curve]
    ylim: tuple[float, float] | None = None
    #: A horizontal line shared by every curve (value, legend label), e.g. the 80 % threshold.
    threshold: tuple[float, str] | None = None


@dataclass(frozen=True)
class Figure:
    """A title over rows of panels."""

    title: str
    rows: list[list[Panel]] = field(default_factory=list)


def _learning_panels(
    reports: Sequence[dict[str, Any]], labels: Sequence[str], name: str
) -> list[Panel]:
    """⟨R⟩ and success-rate panels of linear-learner reports, one curve per report."""
    threshold = reports[0]["protocol"]["success_threshold"]
    goal = max((max(r["reward_mean"], default=0.0) for r in reports), default=0.0)

    def curves(mean: str, sem: str) -> list[Curve]:
        return [
            Curve(label, r["eval_steps"], r[mean], r[sem])
            for r, label in zip(reports, labels, strict=True)
        ]

    return [
        Panel(
            f"{name}: ⟨R⟩",
            STEPS,
            RETURN,
            curves("reward_mean", "reward_sem"),
            ylim=(0.0, max(10.0, goal * 1.05)),
        ),
        Panel(
            f"{name}: success rate",
            STEPS,
            SUCCESS,
            curves("success_mean", "success_sem"),
            ylim=(0.0, 1.0),
            threshold=(threshold, f"{threshold:.0%} success (threshold)"),
        ),
    ]


def _scheme_label(report: dict[str, Any]) -> str:
    """``regular learning`` or ``Strategy n[, metric], N_source = k``."""
    c = report["curriculum"]
    if c is None:
        return "regular learning"
    number = int(c["strategy"].rsplit("-", 1)[1])
    metric = f" ({c['similarity']})" if number in (3, 4) else ""
    return f"Strategy {number}{metric}, N_source = {c['n_source']}"


def linear_figure(report: dict[str, Any]) -> Figure:
    """The learning curves of one ``train-linear`` report."""
    name = f"{report['scenario']}, {report['frame']}, {report['repr'].upper()}"
    label = f"{_scheme_label(report)} ({len(report['runs'])} runs)"
    return Figure(
        f"Linear Q(λ) learning curves: {name}",
        [_learning_panels([report], [label], report["repr"].upper())],
    )


def table9_figure(table: dict[str, Any], repr: str | None = None) -> Figure:
    """Fig. 9.2/9.3: one curve per frame, one row of panels per representation."""
    results = table["results"]
    reprs = list(dict.fromkeys(r["repr"] for r in results))
    if repr is not None:
        if repr not in reprs:
            raise ValueError(f"no {repr!r} rows in this table (it has {', '.join(reprs)})")
        reprs = [repr]
    rows = []
    for rp in reprs:
        reports = [r for r in results if r["repr"] == rp]
        number = "9.2" if rp == "rbf" else "9.1"
        rows.append(
            _learning_panels(
                reports, [r["frame"] for r in reports], f"{rp.upper()} (Tab. {number})"
            )
        )
    return Figure("Learning curves per frame, Extension-of-Reach (Fig. 9.2/9.3)", rows)


def _fastest(reports: Sequence[tuple[int, dict[str, Any]]]) -> int | None:
    """The index of the row that reached the threshold first (then: higher R_global)."""
    reached = [
        (r["steps_to_threshold"], -r["r_global_mean"], i)
        for i, r in reports
        if r["steps_to_threshold"] is not None
    ]
    return min(reached)[2] if reached else None


def table10_figure(table: dict[str, Any], rows: str = "fastest") -> Figure:
    """Fig. 10.3/10.4/10.5: regular learning, the fastest Strategy 1 row and the fastest row
    overall (``rows="fastest"``), or every row (``rows="all"``)."""
    results = table["results"]
    indexed = list(enumerate(results))
    if rows == "all":
        chosen = list(range(len(results)))
    elif rows == "fastest":
        regular = next((i for i, r in indexed if r["curriculum"] is None), None)
        first = _fastest(
            [
                (i, r)
                for i, r in indexed
                if r["curriculum"] and r["curriculum"]["strategy"] == "strategy-1"
            ]
        )
        best = _fastest([(i, r) for i, r in indexed if r["curriculum"]])
        chosen = list(dict.fromkeys(i for i in (regular, first, best) if i is not None))
    else:
        raise ValueError(f"rows must be 'fastest' or 'all', got {rows!r}")
    reports = [results[i] for i in chosen]
    repr = table["repr"]
    number, figure = {"fsr": ("10.1", "10.3"), "rbf": ("10.2", "10.4")}.get(repr, ("10.3", "10.5"))
    return Figure(
        f"Skill transfer, {repr.upper()} learner (Tab. {number}, Fig. {figure})",
        [_learning_panels(reports, [_scheme_label(r) for r in reports], repr.upper())],
    )


def _accuracy_curve(label: str, runs: Sequence[dict[str, Any]], reference: float | None) -> Curve:
    """Mean ± SEM accuracy over the runs of one cell (SEM 0 for a single run)."""
    steps = [p["step"] for p in runs[0]["curve"]]
    acc = np.array([[p["accuracy"] for p in r["curve"]] for r in runs], dtype=np.float64)
    sem = acc.std(axis=0, ddof=1) / math.sqrt(len(runs)) if len(runs) > 1 else 0.0 * acc[0]
    return Curve(label, steps, acc.mean(axis=0).tolist(), sem.tolist(), reference)


def ham_figure(results: dict[str, Any]) -> Figure:
    """Fig. 12.5 (Tab. 12.1) or the Tab. C.1 setup: accuracy during training per glance count,
    with the thesis' final accuracy as a dashed line where the runs had the thesis' setup."""
    dataset = Path(str(results["dataset"])).name
    differences = results.get("thesis_differences") or []
    curves = []
    c1 = False
    for g, cell in results["runs"].items():
        n = int(g)
        glances = f"{n} glance{'s' if n > 1 else ''}"
        if isinstance(cell, dict):  # Tab. C.1: learned and random locations
            c1 = True
            for policy, table in (
                ("learned", thesis.TABLE_C1_LEARNED),
                ("random", thesis.TABLE_C1_RANDOM),
            ):
                ref = table.get(n)
                curves.append(
                    _accuracy_curve(
                        f"{glances}, {policy} locations",
                        cell[policy],
                        None if ref is None or differences else ref[0],
                    )
                )
        else:
            ref = thesis.TABLE_12_1_DATASET.get(n)
            reference = None if ref is None or differences else ref[0]
            curves.append(_accuracy_curve(glances, cell, reference))
    title = (
        "HAM accuracy during training (Tab. C.1 setup)"
        if c1
        else "HAM accuracy during training (Fig. 12.5)"
    )
    note = (
        "no thesis line: not the thesis' setup"
        if differences
        else "dashed: the thesis' final accuracy"
    )
    panel = Panel(
        f"dataset: {dataset}; {note}",
        "training steps (batches)",
        "accuracy (fraction classified correctly)",
        curves,
    )
    return Figure(title, [[panel]])


def _reward_curve(label: str, runs: Sequence[dict[str, Any]], reference: float | None) -> Curve:
    """Mean ± SEM of the evaluated ⟨R⟩ over the runs of one cell (SEM 0 for a single run)."""
    episodes = [p["episode"] for p in runs[0]["curve"]]
    r = np.array([[p["mean_reward"] for p in run["curve"]] for run in runs], dtype=np.float64)
    sem = r.std(axis=0, ddof=1) / math.sqrt(len(runs)) if len(runs) > 1 else 0.0 * r[0]
    return Curve(label, episodes, r.mean(axis=0).tolist(), sem.tolist(), reference)


def _raa3c_reference(tag: str) -> float | None:
    """Tab. 11.1's best ⟨R⟩ of a ``learned-gN`` or ``random-gN`` cell."""
    policy, _, glimpses = tag.partition("-g")
    table = {"learned": thesis.TABLE_11_1_LEARNED, "random": thesis.TABLE_11_1_RANDOM}
    if policy not in table or not glimpses.isdigit():
        return None
    ref = table[policy].get(int(glimpses))
    return None if ref is None else ref[0]


def raa3c_figure(results: dict[str, Any]) -> Figure:
    """Fig. 11.3–11.6: ⟨R⟩ over the training episodes, one panel per figure of the
    experiment, with Tab. 11.1's best ⟨R⟩ as a dashed line where it has one."""
    panels = [
        Panel(
            panel["title"],
            "training episodes",
            "⟨R⟩ (mean return of an episode of the policy)",
            [
                _reward_curve(tag, results["runs"][tag], _raa3c_reference(tag))
                for tag in panel["tags"]
            ],
        )
        for panel in results["panels"]
    ]
    return Figure(f"RAA3C on Tool-Centered ({results['raa3c']})", [panels])


def run_figure(result: dict[str, Any]) -> Figure:
    """The evaluation curve of one agent run's ``result.json``."""
    curve = result["curve"]
    if "accuracy" in curve[0]:
        steps = [p["step"] for p in curve]
        line = Curve(
            f"{result['glances']} glances",
            steps,
            [p["accuracy"] for p in curve],
            [0.0] * len(curve),
        )
        panels = [
            Panel(
                "HAM: accuracy",
                "training steps",
                "accuracy of the final classification",
                [line],
                ylim=(0.0, 1.0),
            )
        ]
        return Figure(f"HAM on {result['dataset']}, seed {result['seed']}", [panels])
    if "mean_reward" in curve[0]:
        episodes = [p["episode"] for p in curve]
        line = Curve(
            f"{result['glimpses']} glimpses",
            episodes,
            [p["mean_reward"] for p in curve],
            [p["sem"] for p in curve],
        )
        panels = [Panel("RAA3C: ⟨R⟩", "training episodes", RETURN, [line])]
        return Figure(f"RAA3C on Tool-Centered, seed {result['seed']}", [panels])
    steps = [p["step"] for p in curve]
    zero = [0.0] * len(curve)
    label = f"seed {result['seed']}"
    panels = [
        Panel("DQN: ⟨R⟩", STEPS, RETURN, [Curve(label, steps, [p["reward"] for p in curve], zero)])
    ]
    if curve[0]["success"] is not None:
        success = Curve(label, steps, [p["success"] for p in curve], zero)
        panels.append(Panel("DQN: success rate", STEPS, SUCCESS, [success], ylim=(0.0, 1.0)))
    return Figure(f"DQN on {result.get('env_id', 'scaffolding/ExtensionOfReach-v0')}", [panels])


def ranking_figure(ranking: dict[str, Any]) -> Figure:
    """⟨M⟩ of each frame against the number of cells K, ± its standard error over repeats."""
    frames: dict[str, list[dict[str, Any]]] = {}
    for r in ranking["results"]:
        frames.setdefault(r["frame"], []).append(r)
    curves = [
        Curve(frame, [r["cells"] for r in rs], [r["mean"] for r in rs], [r["sem"] for r in rs])
        for frame, rs in frames.items()
    ]
    unit = ranking["unit"]
    panel = Panel(
        f"⟨M⟩ per action set ({ranking['estimator']})", "cells K", f"⟨M⟩ ({unit})", curves
    )
    return Figure("Mutual information of the action sets (rank-actions)", [[panel]])


def csv_figure(text: str, name: str) -> Figure:
    """The learning curves of a ``train-linear --logdir`` ``curve.csv``."""
    rows = list(csv.DictReader(io.StringIO(text)))
    columns = ("step", "reward_mean", "reward_sem", "success_mean", "success_sem", "runs")
    if not rows or any(c not in rows[0] for c in columns):
        raise ValueError(f"not a train-linear curve.csv: expected the columns {', '.join(columns)}")
    report: dict[str, Any] = {c: [float(r[c]) for r in rows] for c in columns[1:5]}
    report.update(eval_steps=[float(r["step"]) for r in rows], protocol={"success_threshold": 0.8})
    label = f"{int(float(rows[0]['runs']))} runs"
    return Figure(
        f"Linear Q(λ) learning curves: {name}", [_learning_panels([report], [label], "linear")]
    )


def figure_from(doc: dict[str, Any], *, repr: str | None = None, rows: str = "fastest") -> Figure:
    """The figure of a JSON document, recognised by its content."""
    if not isinstance(doc, dict):
        raise ValueError(f"not a figure's data: a JSON {type(doc).__name__}")
    if "curve" in doc and "seed" in doc and "runs" not in doc:
        return run_figure(doc)
    if "unit" in doc and "results" in doc and "ranking" not in doc:
        return ranking_figure(doc)
    if "eval_steps" in doc:
        return linear_figure(doc)
    if "rows_planned" in doc:
        return table10_figure(doc, rows)
    if "results" in doc and "ranking" in doc:
        return table9_figure(doc, repr)
    if "runs" in doc and "dataset" in doc:
        return ham_figure(doc)
    if "raa3c" in doc:
        return raa3c_figure(doc)
    raise ValueError(
        "not a figure's data: expected a train-linear --json report or curve.csv, "
        "table-9.json, table-10-*.json, a HAM or an RAA3C results.json, a run's result.json "
        "or a rank-actions --format json ranking"
    )


#: Legend entries a panel holds inside its axes; more go beside it, in columns of at most
#: ``_LEGEND_COLUMN``.
_LEGEND_INSIDE = 8
_LEGEND_COLUMN = 16


def _legend_entries(panel: Panel) -> int:
    """The entries of a panel's legend: its curves, their thesis lines and the threshold."""
    references = sum(c.reference is not None for c in panel.curves)
    return len(panel.curves) + references + (panel.threshold is not None)


def draw(figure: Figure) -> MplFigure:
    """The matplotlib figure (not shown, not saved)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import EngFormatter
    except ImportError as e:
        raise ImportError("drawing needs matplotlib: pip install 'scaffolding[torch]'") from e
    n_rows, n_cols = len(figure.rows), max(len(r) for r in figure.rows)
    # A long legend would hide curves: it goes beside its panel, in a wider figure.
    entries = [[_legend_entries(panel) for panel in row] for row in figure.rows]
    width = 6.4 * n_cols * (1.5 if max(map(max, entries)) > _LEGEND_INSIDE else 1.0)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(width, 4.6 * n_rows), squeeze=False, layout="constrained"
    )
    fig.suptitle(figure.title)
    styles = ["-", "--", "-.", ":"]
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    for row_axes, row, row_entries in zip(axes, figure.rows, entries, strict=True):
        for ax, panel, n_entries in zip(row_axes, row, row_entries, strict=True):
            for k, c in enumerate(panel.curves):
                colour = f"C{k % 10}"
                lo = [m - s for m, s in zip(c.mean, c.sem, strict=True)]
                hi = [m + s for m, s in zip(c.mean, c.sem, strict=True)]
                ax.fill_between(c.steps, lo, hi, color=colour, alpha=0.2, linewidth=0)
                ax.plot(
                    c.steps,
                    c.mean,
                    color=colour,
                    linestyle=styles[k % len(styles)],
                    marker=markers[k % len(markers)],
                    markersize=4,
                    label=c.label,
                )
                if c.reference is not None:
                    ax.axhline(
                        c.reference,
                        color=colour,
                        linestyle=(0, (4, 3)),
                        linewidth=1,
                        label=f"thesis: {c.label}",
                    )
            if panel.threshold is not None:
                value, label = panel.threshold
                ax.axhline(value, color="black", linestyle=":", linewidth=1.2, label=label)
            ax.set_title(panel.title)
            ax.set_xlabel(panel.xlabel)
            ax.set_ylabel(panel.ylabel)
            if panel.ylim is not None:
                ax.set_ylim(*panel.ylim)
            ax.set_xlim(left=0)
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))
            ax.grid(alpha=0.3)
            if n_entries > _LEGEND_INSIDE:
                columns = math.ceil(n_entries / _LEGEND_COLUMN)
                ax.legend(
                    fontsize="small", loc="upper left", bbox_to_anchor=(1.02, 1), ncols=columns
                )
            else:
                ax.legend(fontsize="small")
        for ax in row_axes[len(row) :]:
            ax.set_visible(False)
    return fig


def save(figure: Figure, path: Path) -> None:
    """Draws the figure into ``path`` (PNG, SVG or PDF, by its suffix)."""
    import matplotlib.pyplot as plt

    fig = draw(figure)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as f:
        fig.savefig(f, format=path.suffix.lstrip(".") or "png", dpi=110)
    plt.close(fig)


@dataclass
class PlotArgs:
    """The flags of ``python -m scaffolding.plots``."""

    file: Annotated[Path, tyro.conf.Positional]
    """the figure's data (JSON, or a train-linear curve.csv)"""
    out: Path
    """the image to write (.png, .svg or .pdf)"""
    force: bool = False
    """replace an existing --out"""
    repr: Literal["fsr", "rbf"] | None = None
    """table-9.json: only this representation"""
    rows: Literal["fastest", "all"] = "fastest"
    """table-10-*.json: the thesis' selection of rows, or every row"""


def main(argv: Sequence[str] | None = None) -> None:
    """Draws the figure of a JSON file."""
    options = _cli.parse(
        PlotArgs, argv, module="scaffolding.plots", doc=__doc__, check=lambda _: None
    )
    _cli.check_output(options.out, FORMATS, force=options.force)
    try:
        text = options.file.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise _cli.UsageError(f"{options.file}: not a text file (JSON or CSV): {e}") from e
    try:
        if options.file.suffix.lower() == ".csv":
            figure = csv_figure(text, options.file.parent.name or str(options.file))
        else:
            figure = figure_from(json.loads(text), repr=options.repr, rows=options.rows)
    except (ValueError, KeyError, TypeError, IndexError) as e:
        raise _cli.UsageError(f"{options.file}: {e}") from e
    save(figure, options.out)


if __name__ == "__main__":
    _cli.run(main)
