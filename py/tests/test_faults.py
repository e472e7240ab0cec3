"""Fault injection for every trainer (see ``faults.py``): killed runs resume to the same
parameters, damaged checkpoints are refused by name; and a NaN or infinity that enters a
trainer's inputs is reported at the step where it enters."""

from __future__ import annotations

import multiprocessing
import pickle
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("torch")

import torch

import scaffolding
from faults import (
    Trainer,
    assert_damaged_checkpoints_are_refused,
    assert_resumes_like_an_uninterrupted_run,
)
from scaffolding.agents import dqn, finite, glances, ham, raa3c

_HAM = "--dataset synthetic --glances 2 --batch-size 8 --eval-every 0 --eval-batches 2"
_DQN = (
    "--learning-starts 300 --buffer-size 2000 --hidden 32 32 32 --eval-points 2 --eval-episodes 4"
)
_RAA3C = "--glimpses 1 --workers 2 --eval-points 2 --eval-episodes 1 --sync-every 2"

#: One line per trainer: a run of a few seconds that writes a checkpoint every tenth of it,
#: and the length of its shortest run that writes one.
TRAINERS = {
    "ham": Trainer(
        "scaffolding.agents.ham",
        (*_HAM.split(), "--checkpoint-every", "40", "--threads", "1", "--no-progress"),
        length=("--steps", "400"),
        short="40",
    ),
    "dqn": Trainer(
        "scaffolding.agents.dqn",
        (*_DQN.split(), "--checkpoint-every", "200", "--no-progress"),
        length=("--steps", "2000"),
        short="200",
        parameters="network",
    ),
    # Lockstep workers: asynchronous ones interleave their updates as the system runs them.
    "raa3c": Trainer(
        "scaffolding.agents.raa3c",
        (*_RAA3C.split(), "--checkpoint-every", "1", "--no-progress"),
        length=("--episodes", "8"),
        short="1",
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


class PoisonedStep(gym.Wrapper[Any, Any, Any, Any]):
    """An environment whose ``at``-th step returns ``value`` in the observation's first entry
    (``part="observation"``) or as the reward."""

    def __init__(self, env: gym.Env[Any, Any], at: int, part: str, value: float) -> None:
        super().__init__(env)
        self.at, self.part, self.value, self.steps = at, part, value, 0

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps == self.at:
            if self.part == "observation":
                obs = np.array(obs, copy=True)
                obs.flat[0] = self.value
            else:
                reward = self.value
        return obs, reward, terminated, truncated, info


@pytest.mark.parametrize("part", ["observation", "reward"])
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_dqn_reports_a_non_finite_input_at_the_step_it_enters(
    part: str, value: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    make_env = dqn.make_env
    monkeypatch.setattr(dqn, "make_env", lambda args: PoisonedStep(make_env(args), 7, part, value))
    args = dqn.Args(steps=40, learning_starts=5, eval_points=1, eval_episodes=2, progress=False)
    with pytest.raises(scaffolding.NonFiniteInputError, match=f"step 7: the {part} "):
        dqn.train(args)


@pytest.mark.parametrize("part", ["observation", "reward"])
@pytest.mark.parametrize("mode", ["lockstep", "async"])
def test_raa3c_reports_a_non_finite_input_at_the_step_it_enters(part: str, mode: str) -> None:
    from scaffolding.agents.raa3c import training

    args = raa3c.Args(glimpses=2, workers=2, buffer=4, mode=mode)  # type: ignore[arg-type]
    shape = raa3c.Shape.of(args, 10)
    master = raa3c.RAA3C(shape)
    optimizer = raa3c.SharedAdam(master.parameters(), args.learning_rate)
    entered = f"step 6: the {part} of episode 4 of worker 1 "
    if mode == "lockstep":
        lockstep = raa3c.Lockstep(args, master, optimizer, torch.device("cpu"), lambda _: None)
        lockstep.envs[1] = PoisonedStep(lockstep.envs[1], 6, part, np.nan)
        with pytest.raises(scaffolding.NonFiniteInputError, match=entered):
            lockstep.round(4, 5)
        return
    counters = [multiprocessing.Array("q", 2), multiprocessing.Value("q", 0)]
    shared = raa3c.Shared(master, optimizer, multiprocessing.Lock(), *counters, 0, None)
    env = PoisonedStep(raa3c.make_env(), 6, part, np.nan)
    obs, info = env.reset(seed=3)
    generator = torch.Generator().manual_seed(0)
    stats = raa3c.EpisodeStats(worker=1, episode=4)
    with pytest.raises(scaffolding.NonFiniteInputError, match=entered):
        training._episode(raa3c.RAA3C(shape), env, obs, info, args, shared, generator, stats)


def test_a_workers_own_error_reaches_the_coordinator_as_itself() -> None:
    # The RAA3C's workers send the package's errors through a queue, pickled.
    error = pickle.loads(pickle.dumps(scaffolding.NonFiniteInputError("at training step 3")))
    assert type(error) is scaffolding.NonFiniteInputError and str(error) == "at training step 3"
