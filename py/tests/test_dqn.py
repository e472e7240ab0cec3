"""The deep Q-learner: masked choices and targets, learning on a chain, the network's layout,
batched evaluation, checkpoints and resumption, the exported policy, the CLI and the table."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import scaffolding

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")
# The machines that run these tests are small and shared: one thread is faster there.
torch.set_num_threads(1)

from safetensors.torch import load_file  # noqa: E402

from scaffolding.agents import dqn, masks  # noqa: E402
from scaffolding.envs import ExtensionOfReachEnv  # noqa: E402
from scaffolding.experiments.dqn import table_10_3  # noqa: E402
from scaffolding.vector import ExtensionOfReachVectorEnv  # noqa: E402

#: A run small enough for a test: 1500 steps, learning from step 200 on, 2 evaluation points.
SMALL = [
    "--steps",
    "1500",
    "--learning-starts",
    "200",
    "--buffer-size",
    "1000",
    "--epsilon-decay-steps",
    "1000",
    "--hidden",
    "32",
    "32",
    "32",
    "--eval-points",
    "2",
    "--eval-episodes",
    "4",
    "--threads",
    "1",
    "--no-progress",
]


def cli(
    *argv: str, module: str = "scaffolding.agents.dqn", timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """Runs a CLI in a new process."""
    return subprocess.run(
        [sys.executable, "-m", module, *argv], capture_output=True, text=True, timeout=timeout
    )


def result_of(done: subprocess.CompletedProcess[str]) -> dict[str, object]:
    assert done.returncode == 0, done.stderr
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def test_the_frame_choices_are_the_worlds_frames() -> None:
    import typing

    assert list(typing.get_args(dqn.Frame)) == list(dqn._native.FRAMES)


def test_masked_greedy_choice_takes_the_best_allowed_action() -> None:
    q = torch.tensor([[1.0, 5.0, 3.0, 3.0], [2.0, 2.0, 1.0, 0.0], [0.0, 4.0, 9.0, 1.0]])
    mask = torch.tensor(
        [[True, False, True, True], [True, True, True, True], [False, False, False, False]]
    )
    # Row 0: 5 is masked, 3 ties between 2 and 3 (the lowest wins); row 1: a tie of all
    # allowed; row 2: a dead end, the unmasked best.
    assert masks.masked_argmax(q, mask).tolist() == [2, 0, 2]
    assert masks.masked_max(q, mask).tolist() == [3.0, 2.0, 9.0]


def test_masked_td_target_maximises_over_the_next_allowed_actions() -> None:
    next_q = torch.tensor([[10.0, 1.0, 2.0], [10.0, 1.0, 2.0], [10.0, 1.0, 2.0]])
    next_mask = torch.tensor([[False, True, True], [False, True, True], [False, False, False]])
    reward = torch.tensor([1.0, 1.0, 0.0])
    terminated = torch.tensor([False, True, False])
    y = dqn.td_target(reward, terminated, next_q, next_mask, gamma=0.5)
    # 1 + 0.5·2 (10 is not allowed); terminated: no bootstrap; dead end: the max of all.
    assert y.tolist() == [2.0, 1.0, 5.0]


@pytest.mark.parametrize(("truncation", "expected"), [("terminal", 1.0), ("bootstrap", 2.0)])
def test_a_step_at_the_step_limit_ends_the_return_only_as_alg_5_does(
    truncation: str, expected: float
) -> None:
    """Alg. 5: "if goal achieved or end of episode then terminal" (δ = r); bootstrapping
    treats the step limit as no part of the task."""
    assert dqn.ends_return(True, False, truncation)  # the goal ends it either way
    assert not dqn.ends_return(False, False, truncation)
    ended = torch.tensor([dqn.ends_return(False, True, truncation)])
    y = dqn.td_target(
        torch.tensor([1.0]), ended, torch.tensor([[2.0, 4.0]]), torch.tensor([[True, False]]), 0.5
    )
    assert y.tolist() == [expected]  # r = 1, γ·max over the allowed = 0.5·2


def test_the_presets_set_the_two_choices_and_a_flag_overrides_its_preset() -> None:
    def choices(*flags: str) -> tuple[object, object]:
        args = dqn.with_preset(dqn.parse_args(list(flags)))
        return args.loss, args.truncation

    assert choices() == ("mse", "terminal")  # Alg. 5 as written is the default
    assert choices("--preset", "tuned") == ("huber", "bootstrap")
    assert choices("--preset", "tuned", "--loss", "mse") == ("mse", "bootstrap")
    assert choices("--truncation", "bootstrap") == ("mse", "bootstrap")


def _chain_obs(state: int) -> np.ndarray:
    obs = np.zeros(11, dtype=np.float32)
    obs[state] = 1.0  # the state as a one-hot among the distances
    obs[6] = 1.0  # home selected
    return obs


def test_learned_q_converges_to_the_chain_values() -> None:
    """States 0 → 1 → 2 → goal: action 0 moves right (reward 1 on reaching the goal), action 1
    stays, action 2 is never allowed. Q*(s, right) = γ^(2−s), Q*(s, stay) = γ·Q*(s, right)."""
    torch.manual_seed(0)
    gamma = 0.9
    network = dqn.QNetwork(3, hidden=(64, 64))
    with torch.no_grad():
        # The never-allowed action looks best: a target over all actions would chase it.
        network.head.bias[2] = 5.0
    target = dqn.QNetwork(3, hidden=(64, 64))
    target.load_state_dict(network.state_dict())
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-3)
    buffer = dqn.ReplayBuffer(64, 11, 3)
    allowed = np.array([True, True, False])
    for s in range(3):
        for a in (0, 1):
            s_next = s + 1 if a == 0 else s
            goal = s_next == 3
            buffer.add(_chain_obs(s), a, float(goal), _chain_obs(min(s_next, 2)), goal, allowed)
    rng = np.random.default_rng(0)
    for step in range(1, 4001):
        dqn.learn(network, target, optimizer, buffer.sample(rng, 32), gamma)
        if step % 100 == 0:
            target.load_state_dict(network.state_dict())
    with torch.no_grad():
        q = network(torch.from_numpy(np.stack([_chain_obs(s) for s in range(3)])))
    right = torch.tensor([gamma**2, gamma, 1.0])
    expected = torch.stack([right, gamma * right], dim=1)
    assert torch.allclose(q[:, :2], expected, atol=0.03), q


def test_network_layout_and_the_one_hot_enters_after_the_last_hidden_layer() -> None:
    network = dqn.QNetwork(11)
    shapes = {k: tuple(v.shape) for k, v in network.state_dict().items()}
    assert shapes == {
        "hidden.0.weight": (256, 6),
        "hidden.0.bias": (256,),
        "hidden.1.weight": (256, 256),
        "hidden.1.bias": (256,),
        "hidden.2.weight": (256, 256),
        "hidden.2.bias": (256,),
        "head.weight": (11, 261),
        "head.bias": (11,),
    }
    x = torch.rand(4, 11)
    home, target = x.clone(), x.clone()
    home[:, 6:], target[:, 6:] = torch.eye(5)[0], torch.eye(5)[1]
    with torch.no_grad():
        # The one-hot's effect is the head's column alone: it passes no hidden layer.
        difference = network(target) - network(home)
        w = network.head.weight
        assert torch.allclose(difference, (w[:, 257] - w[:, 256]).expand(4, -1), atol=1e-5)
        # He initialisation: weight variance ≈ 2 / fan_in, zero biases.
        assert math.isclose(float(network.hidden[1].weight.var()), 2 / 256, rel_tol=0.05)
        assert all(float(p.abs().sum()) == 0 for n, p in network.named_parameters() if "bias" in n)


def test_batched_evaluation_equals_one_world_at_a_time() -> None:
    torch.manual_seed(3)
    network = dqn.QNetwork(11, hidden=(16, 16, 16))
    vector = ExtensionOfReachVectorEnv(num_envs=6, copy=False)
    mean_return, success = dqn.evaluate(network, vector, seed=11)
    returns, solved = [], []
    for i in range(6):
        env = ExtensionOfReachEnv()
        obs, info = env.reset(seed=11 + i)
        total, done, reached = 0.0, False, False
        while not done:
            with torch.no_grad():
                q = network(torch.from_numpy(obs).unsqueeze(0))
            mask = torch.from_numpy(np.asarray(info["action_mask"], dtype=bool)).unsqueeze(0)
            obs, reward, terminated, truncated, info = env.step(int(masks.masked_argmax(q, mask)))
            total += float(reward)
            done, reached = terminated or truncated, terminated
        returns.append(total)
        solved.append(reached)
    assert mean_return == pytest.approx(np.mean(returns), abs=1e-12)
    assert success == np.mean(solved)


def test_exported_policy_reloads_into_the_same_q_values(tmp_path: Path) -> None:
    network = dqn.QNetwork(11)
    env = {"frame": "world", "max_steps": 100}
    dqn.export_policy(tmp_path / "policy", network, frame="world", env=env)
    loaded, card = dqn.load_policy(tmp_path / "policy")
    x = torch.rand(7, 11)
    with torch.no_grad():
        assert torch.equal(network(x), loaded(x))
    tensors = load_file(tmp_path / "policy" / "model.safetensors")
    assert all(t.dtype == torch.float32 for t in tensors.values())
    assert set(tensors) == set(network.state_dict())
    assert card == {
        "format": "scaffolding-policy",
        "version": 1,
        "architecture": "dqn",
        "scenario": "extension-of-reach",
        "frame": "world",
        "env": env,
        "observation": {"kind": "distance", "size": 11, "continuous": 6, "one_hot": 5},
        "hidden": [256, 256, 256],
        "n_actions": 11,
        "actions": list(dqn.ACTIONS),
    }


def test_a_foreign_directory_is_not_a_policy(tmp_path: Path) -> None:
    with pytest.raises(scaffolding.PolicyError, match="not a readable policy"):
        dqn.load_policy(tmp_path)
    dqn.export_policy(tmp_path, dqn.QNetwork(11), frame="world", env={})
    card = json.loads((tmp_path / "card.json").read_text())
    (tmp_path / "card.json").write_text(json.dumps({**card, "hidden": [128, 128, 128]}))
    with pytest.raises(scaffolding.PolicyError, match="do not match"):
        dqn.load_policy(tmp_path)
    with pytest.raises(scaffolding.PolicyError, match="no such policy directory"):
        dqn.load_policy(tmp_path / "nothing")


def test_a_truncated_weights_file_is_a_policy_error_naming_the_directory(tmp_path: Path) -> None:
    dqn.export_policy(tmp_path, dqn.QNetwork(11), frame="world", env={})
    weights = tmp_path / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:1000])
    with pytest.raises(scaffolding.PolicyError, match=f"{tmp_path} is not a readable policy") as e:
        dqn.load_policy(tmp_path)
    assert isinstance(e.value, scaffolding.ScaffoldingError)  # one line on the command lines


def test_a_short_run_writes_its_result_checkpoint_and_policy(tmp_path: Path) -> None:
    result = result_of(cli(*SMALL, "--seed", "5", "--logdir", str(tmp_path)))
    assert [p["step"] for p in result["curve"]] == [750, 1500]  # type: ignore[index]
    for key in ("r_global", "steps_to_threshold", "final_success_rate", "steps_per_second"):
        assert key in result
    assert result["r_global"] == pytest.approx(sum(p["reward"] for p in result["curve"]))  # type: ignore[attr-defined]
    assert json.loads((tmp_path / dqn.RESULT).read_text()) == result
    assert dqn.load_checkpoint(tmp_path / dqn.CHECKPOINT)["step"] == 1500
    _, card = dqn.load_policy(tmp_path / dqn.POLICY)
    assert card["hidden"] == [32, 32, 32] and card["frame"] == "target-tool-goal"
    assert card["env"]["goal_reward"] == 10.0
    if importlib.util.find_spec("tensorboard") is not None:
        assert list(tmp_path.glob("events.out.tfevents.*")), "no TensorBoard scalars"


def test_source_steps_are_steps_of_the_run() -> None:
    args = dqn.parse_args([*SMALL, "--curriculum", "strategy-1", "--n-source", "3"])
    result = dqn.train(args)
    assert result["steps"] == 1500
    assert 0 < result["source_steps"] < 1500 and result["source_episodes"] >= 3


@pytest.mark.parametrize("every", [1, 7])
def test_a_minibatch_is_learned_every_train_frequency_steps_after_learning_starts(
    every: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[None] = []
    learn = dqn.learn

    def counted(*args: Any, **kwargs: Any) -> Any:
        calls.append(None)
        return learn(*args, **kwargs)

    monkeypatch.setattr(dqn, "learn", counted)
    run = ["--steps", "100", "--learning-starts", "30", "--batch-size", "4", "--hidden", "8"]
    run += ["--eval-points", "1", "--eval-episodes", "1", "--no-progress"]
    dqn.train(dqn.parse_args([*run, "--train-frequency", str(every)]))
    assert len(calls) == sum(t % every == 0 for t in range(31, 101))


def test_training_leaves_subnormal_arithmetic_as_it_found_it() -> None:
    subnormal = torch.tensor(1e-40, dtype=torch.float32)
    dqn.train(dqn.parse_args(["--steps", "20", "--eval-points", "1", "--eval-episodes", "1"]))
    assert float(subnormal * 1.0) > 0  # flushed only while training


def test_resuming_with_other_arguments_is_refused(tmp_path: Path) -> None:
    result_of(cli(*SMALL, "--steps", "300", "--logdir", str(tmp_path)))
    done = cli(*SMALL, "--steps", "300", "--gamma", "0.9", "--resume", "--logdir", str(tmp_path))
    assert done.returncode == 2 and "other arguments: ['gamma']" in done.stderr
    assert "Traceback" not in done.stderr


def test_more_steps_extend_a_finished_run_as_if_it_had_been_started_that_long(
    tmp_path: Path,
) -> None:
    first, fresh = tmp_path / "extended", tmp_path / "fresh"
    result_of(cli(*SMALL, "--steps", "600", "--logdir", str(first)))
    earlier = dqn.load_checkpoint(first / dqn.CHECKPOINT)["wall_seconds"]
    extended = result_of(cli(*SMALL, "--steps", "1200", "--resume", "--logdir", str(first)))
    # The run's time adds up over its processes; its rate is the resumed process's own.
    assert earlier > 0
    this_process = 600 / extended["steps_per_second"]  # type: ignore[operator]
    assert extended["wall_seconds"] == pytest.approx(earlier + this_process)
    whole = result_of(cli(*SMALL, "--steps", "1200", "--eval-points", "4", "--logdir", str(fresh)))
    assert [p["step"] for p in extended["curve"]] == [300, 600, 900, 1200]  # type: ignore[index]
    assert extended["curve"] == whole["curve"]
    assert extended["r_global"] == whole["r_global"]
    for a, b in zip(
        dqn.load_policy(first / dqn.POLICY)[0].parameters(),
        dqn.load_policy(fresh / dqn.POLICY)[0].parameters(),
        strict=True,
    ):
        assert torch.equal(a, b)


def test_a_resumption_that_cannot_extend_the_run_is_refused(tmp_path: Path) -> None:
    result_of(cli(*SMALL, "--steps", "600", "--logdir", str(tmp_path)))
    before = (tmp_path / dqn.RESULT).read_bytes()
    for steps, message in [
        (["--steps", "300"], "extend a run, not shorten it to --steps 300"),
        (["--steps", "700"], "extend it to a multiple of 300 steps"),
        (["--steps", "1200", "--eval-points", "3"], "--eval-points 3 does not continue"),
    ]:
        done = cli(*SMALL, *steps, "--resume", "--logdir", str(tmp_path))
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr
        assert (tmp_path / dqn.RESULT).read_bytes() == before


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--curriculum", "strategy-9"], "'--curriculum'. Expected one of"),
        (["--metric", "euclid"], "'--metric'. Expected one of"),
        (["--frame", "polar"], "'--frame'. Expected one of"),
        (["--preset", "paper"], "--preset"),
        (["--truncation", "never"], "--truncation"),
        (["--gamma", "1.5"], "error: --gamma must lie in [0, 1], got 1.5"),
        (["--epsilon-end", "-1"], "error: --epsilon-end must lie in [0, 1], got -1.0"),
        (["--steps", "0"], "--steps must be at least 1"),
        (["--resume"], "--resume needs --logdir"),
        (["--n-source", "500", "--cluster-samples", "100"], "--cluster-samples"),
    ],
)
def test_bad_flags_exit_with_status_2(flags: list[str], message: str) -> None:
    done = cli(*flags)
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr


def test_an_earlier_run_in_the_logdir_is_kept_without_resume_or_force(tmp_path: Path) -> None:
    short = [*SMALL, "--steps", "300", "--logdir", str(tmp_path)]
    first = result_of(cli(*short))
    done = cli(*short)
    assert done.returncode == 2 and "--resume" in done.stderr and "--force" in done.stderr
    assert json.loads((tmp_path / dqn.RESULT).read_text()) == first
    assert result_of(cli(*short, "--force", "--seed", "8"))["seed"] == 8


def test_table_rows_parse_and_bad_rows_exit_with_status_2() -> None:
    assert table_10_3.parse_rows("regular,strategy-3/cos/100,strategy-1/50") == [
        ("none", None, 0),
        ("strategy-3", "cos", 100),
        ("strategy-1", None, 50),
    ]
    assert len(table_10_3.parse_rows("all")) == 37
    assert all(
        table_10_3.parse_row(table_10_3.row_name(r)) == r for r in table_10_3.parse_rows("all")
    )
    done = cli("--rows", "strategy-3/50", module="scaffolding.experiments.table_10_3")
    assert done.returncode == 2 and "unknown row 'strategy-3/50'" in done.stderr


def test_the_best_transfer_row_is_compared_with_regular_learning_and_the_thesis() -> None:
    def row(name: str, r_global: list[float]) -> dict[str, object]:
        curriculum = None if name == "regular" else {"strategy": name.split("/")[0]}
        return {
            "row": name,
            "curriculum": curriculum,
            "r_global_mean": float(np.mean(r_global)),
            "runs": [{"r_global": r} for r in r_global],
        }

    regular = row("regular", [60.0, 100.0, 140.0])
    rows = [regular, row("strategy-1/50", [170.0, 180.0]), row("strategy-3/cos/5000", [90.0])]
    best = table_10_3.best_transfer_ratio(rows)
    assert best is not None and best["row"] == "strategy-1/50"
    assert best["ratio"] == pytest.approx(1.75) and best["low"] < 1.75 < best["high"]
    assert best["thesis"] == pytest.approx(139.33 / 73.61)
    assert table_10_3.best_transfer_ratio(rows[:1]) is None
    assert table_10_3.best_transfer_ratio([row("regular", [0.0, 10.0]), rows[1]]) is None


def test_table_runs_and_writes_its_outputs(tmp_path: Path) -> None:
    rows = "regular,strategy-2/2"
    flags = ["--rows", rows, "--runs", "2", "--steps", "300", "--eval-points", "2"]
    flags += ["--eval-episodes", "3", "--no-progress", "--out", str(tmp_path)]
    done = cli(*flags, module="scaffolding.experiments.table_10_3")
    assert done.returncode == 0, done.stderr
    doc = json.loads((tmp_path / "results.json").read_text())
    assert [r["row"] for r in doc["results"]] == ["regular", "strategy-2/2"]
    regular = doc["results"][0]
    seeds = [r["seed"] for r in regular["runs"]]
    assert seeds == [9001, 9002]
    assert regular["r_global_mean"] == pytest.approx(
        np.mean([r["r_global"] for r in regular["runs"]])
    )
    table = (tmp_path / "table.md").read_text()
    assert "| regular learning |  | 0 |" in table and "73.61 ± 17.47" in table
    assert doc["best_transfer_ratio"] == table_10_3.best_transfer_ratio(doc["results"])
    # The table is not replaced without --force, and nothing runs.
    again = cli(*flags, module="scaffolding.experiments.table_10_3")
    assert again.returncode == 2 and "--force" in again.stderr
    assert (tmp_path / "table.md").read_text() == table


class _CreatesAFile:
    """Unpickled, creates the file ``path``: what a crafted checkpoint could carry."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return open, (str(self.path), "w")


@pytest.mark.parametrize("as_tensor", [True, False])
def test_resuming_from_a_checkpoint_with_a_pickled_environment_runs_no_code(
    tmp_path: Path, as_tensor: bool
) -> None:
    """The environment field holds a pickle that would create a file (as a uint8 tensor, the
    way earlier versions stored the environment, or as bytes): ``--resume`` refuses the
    checkpoint in one line that names it, and the file is not created."""
    import pickle

    run = [*SMALL, "--steps", "300", "--logdir", str(tmp_path)]
    result_of(cli(*run))
    checkpoint = tmp_path / dqn.CHECKPOINT
    state = dqn.load_checkpoint(checkpoint)
    marker = tmp_path / "created-by-the-pickle"
    payload = pickle.dumps(_CreatesAFile(marker))
    state["env"] = torch.frombuffer(bytearray(payload), dtype=torch.uint8) if as_tensor else payload
    dqn.save_checkpoint(state, checkpoint)
    done = cli(*run, "--resume")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(checkpoint) in lines[0], done.stderr
    assert not marker.exists()


def test_another_gymnasium_environment_trains_and_exports_its_policy(tmp_path: Path) -> None:
    run = ["--env-id", "CartPole-v1", "--steps", "600", "--learning-starts", "100"]
    run += ["--eval-points", "2", "--eval-episodes", "3", "--hidden", "16", "--no-progress"]
    result = result_of(cli(*run, "--logdir", str(tmp_path)))
    assert result["env_id"] == "CartPole-v1" and result["frame"] is None
    # CartPole's `terminated` is a fall: no success rate, only returns.
    assert result["final_success_rate"] is None and result["steps_to_threshold"] is None
    assert all(p["reward"] >= 8 for p in result["curve"])  # type: ignore[attr-defined]
    network, card = dqn.load_policy(tmp_path / dqn.POLICY)
    assert card["scenario"] == "CartPole-v1" and card["observation"]["kind"] == "box"
    assert network(torch.zeros(5, 4)).shape == (5, 2)
    assert not (tmp_path / dqn.CHECKPOINT).exists()  # its state would need a pickle


def test_another_environments_action_mask_is_honoured() -> None:
    assert dqn.action_mask({}, (2, 3)).all()
    assert dqn.action_mask({"action_mask": np.array([1, 0], np.int8)}, (2,)).tolist() == [
        True,
        False,
    ]
    # SingleObject through gym.make gives masks in its infos, as another package's might.
    args = dqn.parse_args([*SMALL, "--steps", "300", "--env-id", "scaffolding/SingleObject-v0"])
    assert dqn.train(args)["steps"] == 300


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--env-id", "NoSuchEnv-v0"], "--env-id NoSuchEnv-v0"),
        (["--env-id", "Pendulum-v1"], "Discrete actions"),
        (["--env-id", "CartPole-v1", "--curriculum", "strategy-1"], "--curriculum need"),
        (["--env-id", "CartPole-v1", "--resume", "--logdir", "somewhere"], "pickling"),
    ],
)
def test_an_unsuitable_environment_exits_with_status_2(flags: list[str], message: str) -> None:
    done = cli(*flags, "--steps", "50", "--eval-points", "1", "--no-progress")
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr


#: CartPole-v1 settings in the manner of cleanrl's dqn.py, with two hidden layers of 256 (chosen
#: on seeds 1–3; cleanrl's 120 and 84 held on 3 of the 5 seeds below).
CARTPOLE = [
    "--env-id", "CartPole-v1", "--steps", "100000", "--preset", "tuned", "--gamma", "0.99",
    "--buffer-size", "10000", "--learning-starts", "10000", "--batch-size", "128",
    "--target-update", "500", "--epsilon-end", "0.05", "--epsilon-decay-steps", "50000",
    "--hidden", "256", "256", "--eval-points", "10", "--eval-episodes", "100", "--no-progress",
]  # fmt: skip


@pytest.mark.full
def test_cartpole_is_solved_within_100k_steps() -> None:
    """A mean greedy return ≥ 195 over 100 episodes at an evaluation point within 10⁵ steps,
    on seeds 101–105 (not used to choose the settings), in at least 4 of the 5."""
    best = []
    for seed in range(101, 106):
        result = result_of(cli(*CARTPOLE, "--seed", str(seed), timeout=1800))
        best.append(max(p["reward"] for p in result["curve"]))  # type: ignore[attr-defined]
    print("best mean greedy return per seed:", best)
    assert sum(b >= 195 for b in best) >= 4, best
