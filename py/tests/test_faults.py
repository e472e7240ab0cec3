"""Fault injection for every trainer (see ``faults.py``): killed runs resume to the same
parameters, damaged checkpoints are refused by name; and a NaN or infinity that enters a
trainer's inputs is reported at the step where it enters."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("torch")

import scaffolding
from faults import (
    Trainer,
    assert_damaged_checkpoints_are_refused,
    assert_resumes_like_an_uninterrupted_run,
)
from scaffolding.agents import finite, glances, ham

_HAM = "--dataset synthetic --glances 2 --batch-size 8 --eval-every 0 --eval-batches 2"

#: One line per trainer: a run of a few seconds that writes a checkpoint every tenth of it.
TRAINERS = {
    "ham": Trainer(
        "scaffolding.agents.ham",
        (
            *_HAM.split(),
            "--steps",
            "400",
            "--checkpoint-every",
            "40",
            "--threads",
            "1",
            "--no-progress",
        ),
    ),
}


@pytest.mark.parametrize("name", sorted(TRAINERS))
def test_a_killed_run_resumes_to_the_parameters_of_an_uninterrupted_one(
    name: str, tmp_path: Path
) -> None:
    assert_resumes_like_an_uninterrupted_run(TRAINERS[name], tmp_path, seed=19)


@pytest.mark.parametrize("name", sorted(TRAINERS))
def test_a_damaged_checkpoint_is_refused_by_name(name: str, tmp_path: Path) -> None:
    assert_damaged_checkpoints_are_refused(TRAINERS[name], tmp_path)


def test_check_finite_names_the_input_the_step_and_the_entry() -> None:
    finite.check_finite(np.ones((2, 3)), "observations", 5)
    finite.check_finite(np.arange(4), "actions", 5)  # integers cannot be NaN
    bad = np.ones((2, 3), dtype=np.float32)
    bad[1, 2] = np.inf
    with pytest.raises(scaffolding.NonFiniteInputError, match=r"step 7: rewards .*\(1, 2\).*inf"):
        finite.check_finite(bad, "rewards", 7)
    torch = pytest.importorskip("torch")
    with pytest.raises(scaffolding.NonFiniteInputError, match="step 0: q"):
        finite.check_finite(torch.tensor([0.0, float("nan")]), "q", 0)


class Poisoned:
    """A glance source that writes ``value`` into one taxel from its ``at``-th call on."""

    def __init__(self, source: glances.GlanceSource, at: int, value: float) -> None:
        self.source, self.at, self.value, self.calls = source, at, value, 0

    @property
    def objects(self) -> Any:
        return self.source.objects

    def glance(self, labels: npt.NDArray[np.int64], poses: npt.NDArray[np.float64]) -> Any:
        self.calls += 1
        images = np.array(self.source.glance(labels, poses), dtype=np.float32)
        if self.calls >= self.at:
            images[0, 3, 4] = self.value
        return images


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_ham_reports_a_non_finite_glance_at_the_step_it_enters(value: float) -> None:
    args = ham.Args(glances=2, steps=10, batch_size=4, eval_every=0, eval_batches=1, progress=False)
    source = Poisoned(glances.SyntheticSource(seed=1).grid_dataset(), at=2 * 6 + 2, value=value)
    entered = "step 6: the pressure images of glance 2"
    with pytest.raises(scaffolding.NonFiniteInputError, match=entered):
        ham.train(args, source=source)
