"""The figures of :mod:`scaffolding.plots` on small JSON documents: titles, axis labels and
legend entries, read back from matplotlib's objects."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")

from scaffolding import plots


def report(
    frame: str = "world",
    curriculum: dict[str, Any] | None = None,
    steps_to_threshold: int | None = None,
) -> dict[str, Any]:
    """A two-point ``train-linear --json`` report."""
    return {
        "scenario": "extension-of-reach",
        "frame": frame,
        "repr": "fsr",
        "protocol": {"success_threshold": 0.8},
        "curriculum": curriculum,
        "eval_steps": [100, 200],
        "reward_mean": [1.0, 8.0],
        "reward_sem": [0.5, 0.2],
        "success_mean": [0.1, 0.8],
        "success_sem": [0.05, 0.02],
        "steps_to_threshold": steps_to_threshold,
        "r_global_mean": 9.0,
        "runs": [{}, {}],
    }


def strategy(n: int, n_source: int) -> dict[str, Any]:
    return {"strategy": f"strategy-{n}", "similarity": "pearson", "n_source": n_source}


def legend(ax: Any) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_a_train_linear_report_has_two_labelled_panels_with_the_threshold() -> None:
    fig = plots.draw(plots.figure_from(report()))
    rewards, success = fig.axes
    assert fig.get_suptitle().startswith("Linear Q(λ) learning curves")
    assert rewards.get_xlabel() == success.get_xlabel() == "learning steps"
    assert rewards.get_ylabel().startswith("⟨R⟩")
    assert success.get_ylabel().startswith("success rate")
    assert legend(rewards) == ["regular learning (2 runs)"]
    assert legend(success) == ["regular learning (2 runs)", "80% success (threshold)"]
    # The standard-error band: one filled area per curve.
    assert len(rewards.collections) == 1


def test_table_9_draws_one_curve_per_frame_and_one_row_per_representation() -> None:
    rbf = {**report("goal-tool"), "repr": "rbf"}
    table = {"results": [report("world"), report("goal-tool"), rbf], "ranking": None}
    fig = plots.draw(plots.figure_from(table))
    assert [ax.get_title() for ax in fig.axes] == [
        "FSR (Tab. 9.1): ⟨R⟩",
        "FSR (Tab. 9.1): success rate",
        "RBF (Tab. 9.2): ⟨R⟩",
        "RBF (Tab. 9.2): success rate",
    ]
    assert legend(fig.axes[0]) == ["world", "goal-tool"]
    only_rbf = plots.draw(plots.figure_from(table, repr="rbf"))
    assert legend(only_rbf.axes[0]) == ["goal-tool"]
    with pytest.raises(ValueError, match="no 'fsr' rows"):
        plots.figure_from({**table, "results": [rbf]}, repr="fsr")


def test_table_10_keeps_regular_learning_and_the_fastest_rows_as_the_thesis() -> None:
    table = {
        "repr": "fsr",
        "rows_planned": 4,
        "results": [
            report(),
            report(curriculum=strategy(1, 15), steps_to_threshold=300),
            report(curriculum=strategy(1, 25), steps_to_threshold=200),
            report(curriculum=strategy(3, 25), steps_to_threshold=100),
            report(curriculum=strategy(2, 50)),
        ],
    }
    fig = plots.draw(plots.figure_from(table))
    assert fig.get_suptitle().startswith("Skill transfer, FSR learner (Tab. 10.1")
    assert legend(fig.axes[0]) == [
        "regular learning",
        "Strategy 1, N_source = 25",
        "Strategy 3 (pearson), N_source = 25",
    ]
    every = plots.draw(plots.figure_from(table, rows="all"))
    assert len(legend(every.axes[0])) == 5


def test_ham_curves_name_the_glances_and_draw_the_thesis_accuracy() -> None:
    run = {"curve": [{"step": 0, "accuracy": 0.2}, {"step": 10, "accuracy": 0.9}]}
    fig = plots.draw(plots.figure_from({"dataset": "synthetic", "runs": {"1": [run, run]}}))
    (ax,) = fig.axes
    assert fig.get_suptitle() == "HAM accuracy during training (Fig. 12.5)"
    assert ax.get_xlabel() == "training steps (batches)"
    assert legend(ax) == ["1 glance", "thesis: 1 glance"]
    c1 = plots.figure_from(
        {"dataset": "x.mcap", "runs": {"2": {"learned": [run], "random": [run]}}}
    )
    assert [c.label for c in c1.rows[0][0].curves] == [
        "2 glances, learned locations",
        "2 glances, random locations",
    ]
    assert c1.rows[0][0].curves[0].reference == 0.831


def test_a_long_legend_stands_beside_its_panel_so_it_hides_no_curve() -> None:
    run = {"curve": [{"step": 0, "accuracy": 0.2}, {"step": 10, "accuracy": 0.9}]}
    few = plots.draw(plots.figure_from({"dataset": "synthetic", "runs": {"1": [run]}}))
    many = plots.draw(
        plots.figure_from(
            {"dataset": "synthetic", "runs": {str(g): [run] for g in (1, 2, 3, 4, 6)}}
        )
    )
    ((few_ax,), (many_ax,)) = few.axes, many.axes
    assert len(legend(many_ax)) == 9  # 6 glances have no thesis line
    inside, beside = few_ax.get_legend(), many_ax.get_legend()
    assert inside is not None and beside is not None
    corner = inside.get_window_extent()
    assert few_ax.get_window_extent().contains(corner.x0, corner.y0)
    assert beside.get_window_extent().x0 > many_ax.get_window_extent().x1


def test_the_command_writes_a_png_and_rejects_other_json(tmp_path: Path) -> None:
    data, out = tmp_path / "report.json", tmp_path / "curve.png"
    data.write_text(json.dumps(report()))
    subprocess.run(
        [sys.executable, "-m", "scaffolding.plots", str(data), "--out", str(out)], check=True
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data.write_text("{}")
    bad = subprocess.run(
        [sys.executable, "-m", "scaffolding.plots", str(data), "--out", str(tmp_path / "x.png")],
        check=False,
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2
    assert "not a figure's data" in bad.stderr


def test_one_runs_result_draws_its_curve() -> None:
    dqn = {"seed": 3, "curve": [{"step": s, "reward": s / 10, "success": 0.5} for s in (1, 2)]}
    figure = plots.figure_from(dqn)
    assert [p.title for p in figure.rows[0]] == ["DQN: ⟨R⟩", "DQN: success rate"]
    assert figure.rows[0][0].curves[0].mean == [0.1, 0.2]
    cartpole = {
        **dqn,
        "env_id": "CartPole-v1",
        "curve": [{"step": 1, "reward": 9.0, "success": None}],
    }
    assert [p.title for p in plots.figure_from(cartpole).rows[0]] == ["DQN: ⟨R⟩"]
    ham = {
        "seed": 1,
        "glances": 2,
        "dataset": "synthetic",
        "curve": [{"step": 10, "accuracy": 0.4}],
    }
    assert plots.figure_from(ham).rows[0][0].curves[0].label == "2 glances"
    raa3c = {"seed": 1, "glimpses": 6, "curve": [{"episode": 5, "mean_reward": 0.3, "sem": 0.1}]}
    assert plots.figure_from(raa3c).rows[0][0].curves[0].sem == [0.1]


def test_a_ranking_draws_each_frame_against_k() -> None:
    results = [
        {"frame": f, "cells": k, "mean": m, "sem": 0.01}
        for k in (100, 1000)
        for f, m in (("world", 1.0 + k / 1000), ("target-tool-goal", 1.5 + k / 1000))
    ]
    figure = plots.figure_from({"unit": "bits", "estimator": "plug-in", "results": results})
    curves = figure.rows[0][0].curves
    assert [c.label for c in curves] == ["world", "target-tool-goal"]
    assert curves[1].steps == [100, 1000] and curves[1].mean == [1.6, 2.5]


def test_a_train_linear_curve_csv_draws_its_curves() -> None:
    text = "step,reward_mean,reward_sem,success_mean,success_sem,runs\n1000,1,0.5,0.1,0.05,4\n"
    figure = plots.csv_figure(text, "run")
    assert figure.rows[0][0].curves[0].mean == [1.0] and figure.rows[0][1].curves[0].sem == [0.05]
    with pytest.raises(ValueError, match=r"curve\.csv"):
        plots.csv_figure("a,b\n1,2\n", "run")


def test_a_binary_file_is_one_line_of_error(tmp_path: Path) -> None:
    data = tmp_path / "weights.bin"
    data.write_bytes(bytes(range(256)))
    bad = subprocess.run(
        [sys.executable, "-m", "scaffolding.plots", str(data), "--out", str(tmp_path / "x.png")],
        check=False,
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "not a text file" in bad.stderr and not (tmp_path / "x.png").exists()


def test_importing_the_package_does_not_import_matplotlib() -> None:
    code = "import sys, scaffolding, scaffolding.plots; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
