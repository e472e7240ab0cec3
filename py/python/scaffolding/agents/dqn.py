"""The deep Q-learner of §8.5.2 (Fig. 8.8, Tab. B.9 of the thesis), one file in cleanrl's manner.

The network of Fig. 8.8 splits s_dist (eq. 8.1) into its continuous part (the six distances)
and its binary part (the one-hot picking location): the six distances go through three fully
connected layers of 256 rectified units, the five one-hot entries are concatenated with the
last layer's features, and a linear head gives one Q-value per action. He-normal weights,
zero biases. Learning is DQN's: experience replay (E = 10⁵ transitions, learning from
E_start = 5·10³ on, one minibatch of 32 per step, ``--train-frequency``), a target network
copied every τ = 200 steps, Adam with the constant α = 2.5·10⁻⁴, γ = 0.95, ε-greedy
exploration with ε decaying linearly from 1 to 0.1 over 5·10⁵ steps (the defaults are Tab.
B.9's).

Two choices make the learner, each a flag, both set by ``--preset`` (:data:`PRESETS`):

* ``--loss``: the squared TD error [δ − Q(s, a)]² of Alg. 5 (``mse``; §2.6.1's mean-squared
  Bellman error), or the Huber loss of Mnih et al.'s DQN (``huber``, smooth L1 with β = 1);
* ``--truncation``: an episode ended by the step limit is terminal, δ = r, as Alg. 5 writes
  ("if goal achieved or end of episode then terminal": ``terminal``), or bootstraps from its
  last state as a time limit that is no part of the task should (``bootstrap``; Pardo et
  al., 2018).

``--preset thesis`` (the default) is Alg. 5 as written: ``mse`` and ``terminal``.
``--preset tuned`` is ``huber`` and ``bootstrap``, a stronger learner in our world
(``docs/results/table-10-3.md``). A flag given beside a preset overrides it.

The action masks A(s) (``info["action_mask"]``) are honoured everywhere: exploration draws
among the allowed actions, greedy choices take the best allowed action (ties to the lowest
index), and the TD target maximises over the next state's allowed actions only. In a dead end
(no action allowed) every action counts as allowed.

Evaluation follows the linear learners' protocol (§9.1, §10.1.1; crate ``linear_rl``): at
``--eval-points`` evenly spaced points the greedy policy plays ``--eval-episodes`` episodes
from fresh Extension-of-Reach starts (the same starts at every point), all at once on the
native vector environment with one forward pass per step; R_global (eq. 9.1) and the steps to
the 80 % success threshold are computed by the same Rust code as the linear learners'. With
``--curriculum strategy-1..4`` the run learns through :class:`scaffolding.curriculum.
SkillTransfer` (§7, Tab. 10.3): its source-task steps are steps of the run.

    python -m scaffolding.agents.dqn --steps 500000 --seed 1 --logdir runs/dqn
    python -m scaffolding.agents.dqn --steps 500000 --seed 1 --logdir runs/s3 \\
        --curriculum strategy-3 --metric cos --n-source 100
    python -m scaffolding.agents.dqn --env-id CartPole-v1 --steps 100000 --preset tuned \\
        --gamma 0.99 --buffer-size 10000 --learning-starts 10000 --batch-size 128 \\
        --target-update 500 --epsilon-end 0.05 --epsilon-decay-steps 50000 --hidden 256 256

``--env-id ID`` trains on any registered Gymnasium environment with a flat ``Box``
observation and ``Discrete`` actions, as cleanrl's ``--env-id`` does. The network is then
fully connected on the whole observation (no one-hot part); ``info["action_mask"]`` is
honoured where the environment gives one; the evaluation plays the greedy episodes on
``gym.make_vec`` of it. Success rates and the steps to the threshold are Extension-of-Reach's
only (another environment's ``terminated`` need not be a success: CartPole's is a fall), and
there is no ``--curriculum`` and no checkpoint (its state could not be saved without pickling
it).

The run writes TensorBoard scalars (``train/loss``, ``train/epsilon``,
``train/episode_return``, ``eval/mean_return``, ``eval/success_rate``) when ``tensorboard`` is
installed, a checkpoint ``DIR/checkpoint.pt`` (written atomically, with the replay buffer, the
optimiser, the environment and every random stream: ``--resume`` continues bit for bit, and
with more ``--steps`` extends a run, finished or not, as if it had been started that long), the
greedy policy ``DIR/policy/``, and prints one JSON object, also saved as ``DIR/result.json``.
The checkpoint holds tensors and plain values only, the environment as its own state data
(:meth:`scaffolding.envs.ScaffoldingEnv.state_dict`): opening one runs no code.

The exported policy (format ``scaffolding-policy``, version 1), read by the Rust policy
runtime and by :func:`load_policy`:

* ``policy/model.safetensors``: float32 tensors ``hidden.0.weight`` [256, 6],
  ``hidden.0.bias`` [256], ``hidden.1.weight`` [256, 256], ``hidden.1.bias``,
  ``hidden.2.weight`` [256, 256], ``hidden.2.bias``, ``head.weight`` [n_actions, 256 + 5],
  ``head.bias`` [n_actions];
* ``policy/card.json``: ``{"format": "scaffolding-policy", "version": 1, "architecture":
  "dqn", "scenario": "extension-of-reach", "frame": FRAME, "env": {the environment's
  arguments}, "observation": {"kind": "distance", "size": 11, "continuous": 6, "one_hot": 5},
  "hidden": [256, 256, 256], "n_actions": 11, "actions": [action names, index order]}``.

The forward pass for observations x of shape [B, 11]: h = relu(hidden.0(x[:, :6])),
h = relu(hidden.1(h)), h = relu(hidden.2(h)), q = head(cat([h, x[:, 6:11]], dim=1)). The greedy
action is the argmax of q over the allowed actions (the others set to -inf), ties to the lowest
index; in a dead end, the argmax of the unmasked q.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import itertools
import json
import math
import os
import random
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as F
import tyro
from torch import nn

from scaffolding import _cli, _native
from scaffolding._common import atomic_write
from scaffolding._native import CheckpointError, InvalidConfigError, PolicyError
from scaffolding.agents import rundir
from scaffolding.agents.checkpoints import load_checkpoint, save_checkpoint
from scaffolding.agents.devices import Device, resolve
from scaffolding.agents.dqn_kernels import td_step
from scaffolding.agents.evaluation import Outcome, greedy, play
from scaffolding.agents.finite import check_finite
from scaffolding.agents.masks import masked_max
from scaffolding.agents.policies import FORMAT, VERSION, read_policy, write_policy
from scaffolding.curriculum import METRICS, STRATEGIES, SkillTransfer
from scaffolding.envs import ExtensionOfReachEnv
from scaffolding.vector import ExtensionOfReachVectorEnv

CHECKPOINT = "checkpoint.pt"
RESULT = "result.json"
POLICY = "policy"
SCENARIO = "extension-of-reach"

#: s_dist (eq. 8.1): six distances, then the one-hot picking location.
CONTINUOUS = 6
ONE_HOT = 5

#: The actions of Extension-of-Reach in index order (§8.3.1).
ACTIONS = (
    "select-home",
    "select-target",
    "select-m1",
    "select-m2",
    "select-m3",
    "rotate-negative",
    "rotate-positive",
    "move-axis1-positive",
    "move-axis1-negative",
    "move-axis2-positive",
    "move-axis2-negative",
)


Frame = Literal[
    "world", "tool-fixpoint", "target-tool-goal", "tool-centroid", "target-tool", "goal-tool"
]
"""The action sets of §8.3.1 (``scaffolding._native.FRAMES``), as choices of ``--frame``."""

Curriculum = Literal["none", "strategy-1", "strategy-2", "strategy-3", "strategy-4"]
"""``none`` or a strategy of :data:`scaffolding.curriculum.STRATEGIES`."""


@dataclass
class Args:
    """The arguments of one DQN run (defaults: Tab. B.9 and the protocol of §10.1.1)."""

    steps: int = 500_000
    """learning steps (environment steps, source tasks included)"""
    seed: int = 1
    """seed of every random stream (weights, exploration, replay, environments)"""
    logdir: str | None = None
    """directory for TensorBoard scalars, the checkpoint, the policy and result.json"""
    env_id: str = "scaffolding/ExtensionOfReach-v0"
    """any registered Gymnasium environment with a flat Box observation and Discrete actions"""
    frame: Frame = "target-tool-goal"
    """the action set (coordinate frame of the move actions)"""
    curriculum: Curriculum = "none"
    """skill-transfer strategy: none or strategy-1 … strategy-4 (§7.1)"""
    metric: Literal["cos", "pearson"] = "cos"
    """similarity of strategies 3 and 4: cos (eq. 7.1) or pearson (eq. 7.2)"""
    n_source: int = 100
    """source tasks to solve before the target task (N_source)"""
    cluster_samples: int = 10_000
    """source tasks sampled for the clustering of strategies 3 and 4"""
    buffer_size: int = 100_000
    """transitions the replay buffer holds (E)"""
    learning_starts: int = 5_000
    """transitions stored before learning starts (E_start)"""
    batch_size: int = 32
    """transitions per minibatch"""
    train_frequency: int = 1
    """steps between two minibatch updates (Alg. 5: one every step)"""
    target_update: int = 200
    """steps between two copies of the network into the target network (τ)"""
    learning_rate: float = 2.5e-4
    """Adam's constant learning rate α"""
    gamma: float = 0.95
    """discount factor γ"""
    epsilon_start: float = 1.0
    """exploration rate ε at the first step"""
    epsilon_end: float = 0.1
    """exploration rate ε from epsilon_decay_steps on"""
    epsilon_decay_steps: int = 500_000
    """steps over which ε decays linearly (ε-decay stop)"""
    hidden: tuple[int, ...] = (256, 256, 256)
    """units of the fully connected layers on the distances"""
    preset: Literal["thesis", "tuned"] = "thesis"
    """thesis: Alg. 5 (squared error, step limit terminal); tuned: Huber, bootstrap at the limit"""
    loss: Annotated[Literal["mse", "huber"] | None, tyro.conf.arg(metavar="{mse,huber}")] = None
    """loss of the TD error, squared or Huber; None (left out): the --preset's"""
    truncation: Annotated[
        Literal["terminal", "bootstrap"] | None, tyro.conf.arg(metavar="{terminal,bootstrap}")
    ] = None
    """the step limit ends the return or bootstraps; None (left out): the --preset's"""
    eval_points: int = 25
    """evaluation points, evenly spaced over the run"""
    eval_episodes: int = 100
    """greedy episodes per evaluation point, played at once"""
    success_threshold: float = 0.8
    """success rate of the steps-to-threshold figure"""
    checkpoint_every: int = 50_000
    """steps between checkpoints (one is always written at the end)"""
    resume: bool = False
    """continue from logdir's checkpoint if there is one (with more --steps: extend the run)"""
    force: bool = False
    """start afresh in a logdir that holds an earlier run's checkpoint, result or policy"""
    threads: int = 1
    """torch intra-op threads (0: leave torch's default)"""
    device: Device = "auto"
    """where the networks run: auto (the GPU if torch sees one), cpu or cuda"""
    progress: bool = True
    """show a progress bar on standard error"""


#: The environment of Fig. 8.8's network, the native evaluation and the curricula.
OWN_ENV = Args.env_id

#: The learner's two choices (``loss``, ``truncation``) of each ``--preset``.
PRESETS: dict[str, dict[str, str]] = {
    "thesis": {"loss": "mse", "truncation": "terminal"},
    "tuned": {"loss": "huber", "truncation": "bootstrap"},
}


def with_preset(args: Args) -> Args:
    """``args`` with ``loss`` and ``truncation`` set from the preset where they are not
    given."""
    preset = PRESETS[args.preset]
    return dataclasses.replace(
        args,
        loss=args.loss or preset["loss"],  # type: ignore[arg-type]
        truncation=args.truncation or preset["truncation"],  # type: ignore[arg-type]
    )


#: Fields that may differ between a checkpointed run and its resumption.
_RESUMABLE = {"resume", "force", "threads", "progress", "logdir", "checkpoint_every", "device"}
#: Fields that a resumption may raise together, as :func:`extended` checks.
_EXTENSIBLE = {"steps", "eval_points"}
# A checkpoint written before an argument existed was made with its default.
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Args)}

#: What a checkpoint holds (:meth:`Run.state`).
_CHECKPOINT_KEYS = (
    "args",
    "step",
    "network",
    "target",
    "optimizer",
    "buffer",
    "env",
    "obs",
    "mask",
    "numpy",
    "torch",
    "python",
)


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Command-line flags from :class:`Args` (``--batch-size 32``, ``--curriculum
    strategy-3``), parsed by tyro; ``--help`` shows each field's docstring and default. A bad
    value or combination raises :class:`scaffolding._cli.UsageError`, and so does a
    ``--logdir`` that cannot take the run (see :func:`scaffolding._cli.check_logdir`)."""
    args = _cli.parse(Args, argv, module="scaffolding.agents.dqn", doc=__doc__, check=check_args)
    rundir.check_logdir(args, (CHECKPOINT, RESULT, POLICY))
    return args


def check_args(args: Args) -> str | None:
    """What is wrong with ``args``, or ``None``."""
    counts = (
        "steps",
        "buffer_size",
        "batch_size",
        "train_frequency",
        "target_update",
        "eval_points",
    )
    for name in (*counts, "eval_episodes", "checkpoint_every", "epsilon_decay_steps"):
        if getattr(args, name) < 1:
            return f"--{name.replace('_', '-')} must be at least 1"
    if args.learning_starts < 0 or args.threads < 0 or args.n_source < 0:
        return "--learning-starts, --threads and --n-source must not be negative"
    if args.cluster_samples < max(1, args.n_source):
        return "--cluster-samples must be at least 1 and at least --n-source"
    if args.steps < args.eval_points:
        return "--steps must be at least --eval-points"
    if args.eval_episodes > _native.MAX_ENVS:
        return f"--eval-episodes must be at most {_native.MAX_ENVS}"
    if not args.hidden or min(args.hidden) < 1:
        return "--hidden needs at least one layer of at least 1 unit"
    if args.curriculum != "none" and args.curriculum not in STRATEGIES:
        return f"--curriculum must be none or one of {', '.join(STRATEGIES)}"
    if args.metric not in METRICS:
        return f"--metric must be one of {', '.join(METRICS)}"
    if args.frame not in _native.FRAMES:
        return f"--frame must be one of {', '.join(_native.FRAMES)}"
    if args.preset not in PRESETS:
        return f"--preset must be one of {', '.join(PRESETS)}, got {args.preset!r}"
    if args.loss not in (None, "huber", "mse"):
        return f"--loss must be huber or mse, got {args.loss!r}"
    if args.truncation not in (None, "terminal", "bootstrap"):
        return f"--truncation must be terminal or bootstrap, got {args.truncation!r}"
    if not (math.isfinite(args.learning_rate) and args.learning_rate > 0):
        return "--learning-rate must be finite and positive"
    for name in ("gamma", "epsilon_start", "epsilon_end", "success_threshold"):
        if not 0 <= getattr(args, name) <= 1:
            return f"--{name.replace('_', '-')} must lie in [0, 1], got {getattr(args, name)}"
    if problem := rundir.check_resume(args):
        return problem
    if args.env_id != OWN_ENV and (args.resume or args.curriculum != "none"):
        return (
            f"--resume and --curriculum need --env-id {OWN_ENV}: another environment's state "
            "cannot be checkpointed without pickling it, and the curricula are its tasks"
        )
    return None


# ---------------------------------------------------------------------------------------------
# The network, the learning step and the exported policy


class QNetwork(nn.Module):
    """Fig. 8.8: the distances through rectified layers, the one-hot location joined to the
    last layer's features, a linear head with one Q-value per action. An observation is
    ``continuous`` entries, then ``one_hot`` (for an environment of ``--env-id``: all of its
    entries, none one-hot)."""

    def __init__(
        self,
        n_actions: int,
        hidden: Sequence[int] = (256, 256, 256),
        continuous: int = CONTINUOUS,
        one_hot: int = ONE_HOT,
    ) -> None:
        super().__init__()
        self.continuous, self.one_hot = continuous, one_hot
        widths = [continuous, *hidden]
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in itertools.pairwise(widths))
        self.head = nn.Linear(widths[-1] + one_hot, n_actions)
        for name, p in self.named_parameters():
            if name.endswith("bias"):
                nn.init.zeros_(p)
            else:
                nn.init.kaiming_normal_(p, nonlinearity="relu")

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Q-values ``(B, n_actions)`` of observations s_dist ``(B, 11)``."""
        q: torch.Tensor = self.head(self.layer_inputs(obs)[-1])
        return q

    def layer_inputs(self, obs: torch.Tensor) -> list[torch.Tensor]:
        """The input of each layer (the hidden layers', then the head's) in the forward pass
        of ``obs``: the hand-written gradient (:mod:`scaffolding.agents.dqn_kernels`) reads
        them."""
        h = obs[:, : self.continuous]
        inputs = [h]
        for layer in self.hidden:
            h = F.relu(layer(h))
            inputs.append(h)
        inputs[-1] = torch.cat([h, obs[:, self.continuous :]], dim=1)
        return inputs


def ends_return(terminated: bool, truncated: bool, truncation: str) -> bool:
    """Whether a transition's TD target is its reward alone: where the goal is reached, and
    at the step limit with ``truncation="terminal"`` (Alg. 5)."""
    return terminated or (truncated and truncation == "terminal")


def td_target(
    reward: torch.Tensor,
    terminated: torch.Tensor,
    next_q: torch.Tensor,
    next_mask: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """r + γ·max_{a′ ∈ A(s′)} Q⁻(s′, a′), without the bootstrap where ``terminated`` (see
    :func:`ends_return`)."""
    return reward + gamma * (~terminated).to(reward.dtype) * masked_max(next_q, next_mask)


def learn(
    network: QNetwork,
    target: QNetwork,
    optimizer: torch.optim.Optimizer,
    batch: Sequence[torch.Tensor],
    gamma: float,
    loss: str = "mse",
) -> torch.Tensor:
    """One gradient step on a minibatch (obs, action, reward, next_obs, ends_return,
    next_mask) towards the target network's TD targets with the loss ``loss`` (``mse`` or
    ``huber``); returns the loss. The backward pass and Adam's step are written out for speed
    (:mod:`scaffolding.agents.dqn_kernels`), with autograd's and ``optimizer.step()``'s
    floats."""
    obs, action, reward, next_obs, ended, next_mask = batch
    with torch.no_grad():
        y = td_target(reward, ended, target(next_obs), next_mask, gamma)
    return td_step(network, optimizer, obs, action, y, loss)


def export_policy(
    directory: str | os.PathLike[str],
    network: QNetwork,
    *,
    frame: str | None,
    env: dict[str, Any],
    scenario: str = SCENARIO,
) -> Path:
    """Writes ``directory/model.safetensors`` and ``directory/card.json`` (the format of the
    module docs), each atomically; returns ``directory``. For an environment of ``--env-id``
    the card's ``scenario`` is its id, its ``observation`` of kind ``"box"`` and its actions
    the indices."""
    out = Path(directory)
    n_actions = network.head.out_features
    continuous, one_hot = network.continuous, network.one_hot
    own = scenario == SCENARIO
    card = {
        "format": FORMAT,
        "version": VERSION,
        "architecture": "dqn",
        "scenario": scenario,
        "frame": frame,
        "env": env,
        "observation": {
            "kind": "distance" if own else "box",
            "size": continuous + one_hot,
            "continuous": continuous,
            "one_hot": one_hot,
        },
        "hidden": [layer.out_features for layer in network.hidden],
        "n_actions": n_actions,
        "actions": list(ACTIONS[:n_actions]) if own else [str(a) for a in range(n_actions)],
    }
    write_policy(out, card, network)
    return out


def load_policy(directory: str | os.PathLike[str]) -> tuple[QNetwork, dict[str, Any]]:
    """The network and card of a policy written by :func:`export_policy`; anything else is a
    :class:`PolicyError`."""
    path = Path(directory)
    card, tensors = read_policy(path, "dqn")
    try:
        observation = card.get("observation", {})
        network = QNetwork(
            int(card["n_actions"]),
            [int(h) for h in card["hidden"]],
            int(observation.get("continuous", CONTINUOUS)),
            int(observation.get("one_hot", ONE_HOT)),
        )
        network.load_state_dict(tensors)
    except (KeyError, TypeError, ValueError, AttributeError, RuntimeError) as e:
        raise PolicyError(f"{path}: the weights do not match the card: {e}") from e
    return network, card


# ---------------------------------------------------------------------------------------------
# Experience replay


class ReplayBuffer:
    """The last ``capacity`` transitions in preallocated arrays (a ring)."""

    def __init__(self, capacity: int, obs_size: int, n_actions: int) -> None:
        self.obs = np.zeros((capacity, obs_size), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_size), dtype=np.float32)
        self.action = np.zeros(capacity, dtype=np.int64)
        self.reward = np.zeros(capacity, dtype=np.float32)
        self.ended = np.zeros(capacity, dtype=np.bool_)
        """whether each transition's TD target is its reward alone (:func:`ends_return`)"""
        self.next_mask = np.zeros((capacity, n_actions), dtype=np.bool_)
        self.capacity = capacity
        self.size = 0
        self.position = 0

    _ARRAYS = ("obs", "action", "reward", "next_obs", "ended", "next_mask")

    def add(
        self,
        obs: npt.NDArray[np.float32],
        action: int,
        reward: float,
        next_obs: npt.NDArray[np.float32],
        ended: bool,
        next_mask: npt.NDArray[np.bool_],
    ) -> None:
        """Stores one transition, over the oldest once full."""
        i = self.position
        self.obs[i] = obs
        self.action[i] = action
        self.reward[i] = reward
        self.next_obs[i] = next_obs
        self.ended[i] = ended
        self.next_mask[i] = next_mask
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(
        self, rng: np.random.Generator, batch: int, device: torch.device | None = None
    ) -> tuple[torch.Tensor, ...]:
        """``batch`` transitions drawn uniformly with replacement, as tensors (obs, action,
        reward, next_obs, ended, next_mask) on ``device`` (default: the CPU)."""
        i = rng.integers(self.size, size=batch)
        return tuple(torch.from_numpy(getattr(self, name)[i]).to(device) for name in self._ARRAYS)

    def state(self) -> dict[str, Any]:
        """The contents, for a checkpoint."""
        arrays = {name: torch.from_numpy(getattr(self, name)) for name in self._ARRAYS}
        return {**arrays, "size": self.size, "position": self.position}

    def restore(self, state: dict[str, Any]) -> None:
        """Refills the buffer from :meth:`state`."""
        for name in self._ARRAYS:
            getattr(self, name)[...] = state[name].numpy()
        self.size = int(state["size"])
        self.position = int(state["position"])


# ---------------------------------------------------------------------------------------------
# Environments and evaluation


def make_env(args: Args) -> Any:
    """The learning environment: Extension-of-Reach, through the curriculum if there is one,
    or the environment of ``--env-id`` (see :func:`make_foreign_env`). Ours is not made with
    ``gym.make``: its checker wrappers would cost time on every step."""
    if args.env_id != OWN_ENV:
        return make_foreign_env(args.env_id)
    env = ExtensionOfReachEnv(frame=args.frame)
    if args.curriculum == "none":
        return env
    return SkillTransfer(
        env,
        strategy=args.curriculum,
        metric=args.metric,
        n_source=args.n_source,
        cluster_samples=args.cluster_samples,
    )


def make_foreign_env(env_id: str, num_envs: int = 0) -> Any:
    """``gym.make(env_id)`` (or ``gym.make_vec`` of ``num_envs``) with float32 observations;
    an :class:`scaffolding.InvalidConfigError` unless it is registered and has a flat ``Box``
    observation and ``Discrete`` actions."""
    try:
        if num_envs:
            envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync")
            return gym.wrappers.vector.DtypeObservation(envs, np.float32)
        env = gym.make(env_id)
    except gym.error.Error as e:
        raise InvalidConfigError(f"--env-id {env_id}: {e}") from e
    obs_space, action_space = env.observation_space, env.action_space
    if not (
        isinstance(obs_space, gym.spaces.Box)
        and len(obs_space.shape) == 1
        and isinstance(action_space, gym.spaces.Discrete)
    ):
        raise InvalidConfigError(
            f"--env-id {env_id}: the DQN needs a flat Box observation and Discrete actions, "
            f"not {obs_space} and {action_space}"
        )
    return gym.wrappers.DtypeObservation(env, np.float32)


def action_mask(info: Mapping[str, Any], shape: tuple[int, ...]) -> npt.NDArray[np.bool_]:
    """``info["action_mask"]`` as bools, or every action allowed where the environment gives
    no mask."""
    mask = info.get("action_mask")
    return np.ones(shape, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)


def evaluate(network: QNetwork, env: Any, seed: int) -> tuple[float, float]:
    """Mean return and success rate (the share of episodes that terminated) of one greedy
    episode in each world of the vector environment ``env``, started from the seed ``seed``:
    one forward pass per step for all worlds (:func:`scaffolding.agents.evaluation.play`)."""
    n_actions = network.head.out_features
    device = network.head.weight.device
    obs, info = env.reset(seed=seed)
    mask = action_mask(info, (env.num_envs, n_actions))

    def step(actions: npt.NDArray[np.int64]) -> Outcome:
        nonlocal obs, mask
        obs, reward, terminated, truncated, info = env.step(actions)
        mask = action_mask(info, (env.num_envs, n_actions))
        return reward, terminated, truncated

    with torch.no_grad():
        episodes = play(
            step,
            lambda _episode, _steps: greedy(network, obs, mask, device),
            width=env.num_envs,
            episodes=env.num_envs,
        )
    returns = np.array([e.reward for e in episodes])
    return float(returns.mean()), float(np.mean([e.terminated for e in episodes]))


def epsilon(args: Args, step: int) -> float:
    """ε at learning step ``step`` (0-based): linear from ``epsilon_start`` to
    ``epsilon_end`` over ``epsilon_decay_steps``, then constant."""
    fraction = min(1.0, step / args.epsilon_decay_steps)
    return args.epsilon_start + fraction * (args.epsilon_end - args.epsilon_start)


def extended(args: Args, saved: Mapping[str, Any], path: Path) -> Args:
    """``args`` for resuming the run of ``saved`` arguments from its checkpoint ``path``:
    unchanged for the same ``--steps``; for more steps (``--steps 4000 --resume`` on a
    2000-step run, finished or not), with ``--eval-points`` raised to keep the evaluation
    spacing where it was left as it was. An extended run then evaluates, learns and ends as a
    fresh run of those arguments would, since neither the learning nor ε depends on
    ``--steps``. Raises :class:`CheckpointError` for fewer steps, or for evaluation points
    that do not continue the saved run's."""
    steps, points = saved.get("steps"), saved.get("eval_points")
    if not (isinstance(steps, int) and isinstance(points, int)) or args.steps == steps:
        return args
    if args.steps < steps:
        raise CheckpointError(
            f"{path}: the checkpointed run has {steps} steps; --resume can extend a run, "
            f"not shorten it to --steps {args.steps}"
        )
    if args.eval_points == points and args.steps * points % steps == 0:
        args = dataclasses.replace(args, eval_points=args.steps * points // steps)
    grid = _native.eval_steps(steps=steps, eval_points=points)
    if _native.eval_steps(steps=args.steps, eval_points=args.eval_points)[:points] != grid:
        unit = steps // math.gcd(steps, points)
        raise CheckpointError(
            f"{path}: --steps {args.steps} --eval-points {args.eval_points} does not continue "
            f"the evaluation points of the checkpointed {steps}-step run (every "
            f"{steps / points:g} steps): extend it to a multiple of {unit} steps"
        )
    return args


def _plain(value: object) -> object:
    """Tuples as lists: a checkpoint may hold either for a tuple argument."""
    return list(value) if isinstance(value, tuple) else value


@dataclass
class Run:
    """Everything that evolves during training, as a checkpoint holds it."""

    network: QNetwork
    target: QNetwork
    optimizer: torch.optim.Adam
    buffer: ReplayBuffer
    env: ExtensionOfReachEnv | SkillTransfer[Any, Any]
    rng: np.random.Generator
    """draws the exploratory actions and the minibatches"""
    obs: npt.NDArray[np.float32]
    mask: npt.NDArray[np.bool_]
    step: int = 0
    episodes: int = 0
    episode_return: float = 0.0
    source: bool = False
    """whether the current episode is a source task"""
    source_steps: int = 0
    source_episodes: int = 0
    curve: list[dict[str, Any]] = field(default_factory=list)
    started: float = field(default_factory=time.monotonic)
    """when this process began the run"""
    earlier_seconds: float = 0.0
    """wall-clock seconds of the run's earlier processes, before it was resumed"""

    def wall_seconds(self) -> float:
        """The run's wall-clock seconds so far, over all its processes."""
        return self.earlier_seconds + time.monotonic() - self.started

    def state(self, args: Args) -> dict[str, Any]:
        """The checkpoint contents."""
        return {
            "args": dataclasses.asdict(args),
            "wall_seconds": self.wall_seconds(),
            "step": self.step,
            "episodes": self.episodes,
            "episode_return": self.episode_return,
            "source": self.source,
            "source_steps": self.source_steps,
            "source_episodes": self.source_episodes,
            "curve": self.curve,
            "network": self.network.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "buffer": self.buffer.state(),
            "env": self.env.state_dict(),
            "obs": torch.from_numpy(self.obs.copy()),
            "mask": torch.from_numpy(self.mask.copy()),
            "numpy": self.rng.bit_generator.state,
            "torch": torch.get_rng_state(),
            "python": random.getstate(),
        }

    def restore(self, state: dict[str, Any], args: Args, path: Path) -> Args:
        """Continues from the checkpoint ``path`` (holding ``state``) of a run with the same
        arguments, or of a shorter one that ``args`` extends (see :func:`extended`); returns
        the arguments to continue with."""
        saved = state["args"]
        if not isinstance(saved, dict):
            raise CheckpointError(f"{path}: not a checkpoint of this trainer (no arguments)")
        args = extended(args, saved, path)
        free = _RESUMABLE | (_EXTENSIBLE if args.steps != saved.get("steps") else set())
        changed = [
            k
            for k, v in dataclasses.asdict(args).items()
            if k not in free and _plain(saved.get(k, _DEFAULTS.get(k))) != _plain(v)
        ]
        if changed:
            raise CheckpointError(
                f"{path}: the checkpoint was made with other arguments: {changed}"
            )
        try:
            self._restore(state)
        except (KeyError, TypeError, ValueError, AttributeError, RuntimeError) as e:
            # InvalidStateError is a ValueError: a damaged environment state lands here too.
            raise CheckpointError(f"{path}: not a checkpoint of this trainer ({e})") from e
        return args

    def _restore(self, state: Mapping[str, Any]) -> None:
        """:meth:`restore` of checked arguments; the environment first, since it checks its
        data most closely."""
        self.env.load_state_dict(state["env"])
        self.network.load_state_dict(state["network"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.buffer.restore(state["buffer"])
        self.obs = state["obs"].numpy().copy()
        self.mask = state["mask"].numpy().copy()
        self.rng.bit_generator.state = state["numpy"]
        torch.set_rng_state(state["torch"])
        random.setstate(state["python"])
        for name in ("step", "episodes", "source_steps", "source_episodes"):
            setattr(self, name, int(state[name]))
        self.episode_return = float(state["episode_return"])
        self.source = bool(state["source"])
        self.curve = list(state["curve"])
        # Checkpoints written before it was saved lack it: their earlier time is unknown.
        self.earlier_seconds = float(state.get("wall_seconds", 0.0))


# ---------------------------------------------------------------------------------------------
# The training loop


def _seed_of(seed: int, stream: int) -> int:
    """A 63-bit seed for ``stream`` of the run ``seed``."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1, np.uint64)[0] >> 1)


#: Streams of a run's seed.
_LEARN_ENV, _EVAL_ENV = 0, 1

#: Steps between two scalars of the training loss and between two progress-bar updates.
_LOG_EVERY = 1000


def train(args: Args) -> dict[str, Any]:
    """Trains one DQN and returns the result (what the CLI prints)."""
    problem = check_args(args)
    if problem:
        raise InvalidConfigError(problem)
    with _subnormals_flushed():
        return _train(with_preset(args))


@contextlib.contextmanager
def _subnormals_flushed() -> Iterator[None]:
    """Subnormal floats read and written as zero while training. Adam's moments of a unit
    whose gradient stays zero decay into subnormals within a few hundred steps, and x86 CPUs
    compute on those many times slower: without this a run spends most of its time in Adam.
    No value that matters is that small (the smallest normal float32 is 1.2·10⁻³⁸)."""
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)


def _train(args: Args) -> dict[str, Any]:
    """:func:`train` on checked arguments."""
    if args.threads:
        torch.set_num_threads(args.threads)
    started = time.monotonic()  # the run's own clock starts here too (Run.started)

    # Seeding: every random stream of the run, in one place.
    random.seed(args.seed)
    np.random.seed(args.seed % 2**32)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)

    env = make_env(args)
    obs, info = env.reset(seed=_seed_of(args.seed, _LEARN_ENV))
    check_finite(obs, "the observation of the first reset", 0)
    own = args.env_id == OWN_ENV
    if own:
        eval_env = ExtensionOfReachVectorEnv(
            num_envs=args.eval_episodes, frame=args.frame, copy=False
        )
        world = env.unwrapped.world
        env_arguments, n_actions = dict(world.arguments), world.n_actions
        network = QNetwork(n_actions, args.hidden)
    else:
        eval_env = make_foreign_env(args.env_id, args.eval_episodes)
        env_arguments, n_actions = {"id": args.env_id}, int(env.action_space.n)
        network = QNetwork(n_actions, args.hidden, continuous=len(obs), one_hot=0)
    device = resolve(args.device)
    network.to(device)
    target = copy.deepcopy(network)
    # Fused: one pass over all parameters instead of eight operations per tensor.
    optimizer = torch.optim.Adam(network.parameters(), lr=args.learning_rate, fused=True)
    buffer = ReplayBuffer(args.buffer_size, len(obs), n_actions)
    run = Run(
        network,
        target,
        optimizer,
        buffer,
        env,
        rng,
        obs,
        action_mask(info, (n_actions,)),
        source=bool(info.get("source_task", False)),
        episodes=1,
        source_episodes=int(info.get("source_task", False)),
        started=started,
    )
    logdir = Path(args.logdir) if args.logdir is not None else None
    if logdir is not None:
        logdir.mkdir(parents=True, exist_ok=True)
    # Only our environments save their state without pickling it (see check_args).
    checkpoint = logdir / CHECKPOINT if logdir is not None and own else None
    if args.resume and checkpoint is not None and checkpoint.exists():
        args = run.restore(load_checkpoint(checkpoint, _CHECKPOINT_KEYS), args, checkpoint)
    first_step = run.step
    loss, truncation = args.loss, args.truncation
    assert loss is not None and truncation is not None, "train() sets them from the preset"
    eval_steps = _native.eval_steps(steps=args.steps, eval_points=args.eval_points)
    eval_seed = _seed_of(args.seed, _EVAL_ENV)
    writer = rundir.tensorboard(args.logdir)
    progress = _cli.progress(args.steps, "dqn", enabled=args.progress, initial=run.step)
    try:
        while run.step < args.steps:
            t = run.step
            obs, mask = run.obs, run.mask
            eps = epsilon(args, t)
            if rng.random() < eps:
                allowed = np.flatnonzero(mask)
                pool = allowed if len(allowed) else np.arange(n_actions)
                action = int(pool[rng.integers(len(pool))])
            else:
                with torch.no_grad():
                    action = int(greedy(network, obs[None], mask[None], device)[0])
            next_obs, reward, terminated, truncated, info = run.env.step(action)
            check_finite(next_obs, "the observation", t + 1)
            check_finite(float(reward), "the reward", t + 1)
            next_mask = action_mask(info, (n_actions,))
            ended = ends_return(terminated, truncated, truncation)
            buffer.add(obs, action, float(reward), next_obs, ended, next_mask)
            run.step = t = t + 1
            run.episode_return += float(reward)
            run.source_steps += run.source

            if t > args.learning_starts and t % args.train_frequency == 0:
                batch = buffer.sample(rng, args.batch_size, device)
                value = learn(network, target, optimizer, batch, args.gamma, loss)
                if writer is not None and t % _LOG_EVERY == 0:
                    writer.add_scalar("train/loss", float(value), t)
            if t % args.target_update == 0:
                target.load_state_dict(network.state_dict())

            if terminated or truncated:
                if writer is not None:
                    writer.add_scalar("train/episode_return", run.episode_return, t)
                run.obs, info = run.env.reset()
                check_finite(run.obs, "the observation of a reset", t)
                run.mask = action_mask(info, (n_actions,))
                run.source = bool(info.get("source_task", False))
                run.source_episodes += run.source
                run.episodes += 1
                run.episode_return = 0.0
            else:
                run.obs, run.mask = next_obs, next_mask

            if len(run.curve) < len(eval_steps) and t == eval_steps[len(run.curve)]:
                mean_return, success = evaluate(network, eval_env, eval_seed)
                # Another environment's `terminated` need not be a success (CartPole's falls).
                run.curve.append(
                    {"step": t, "reward": mean_return, "success": success if own else None}
                )
                if writer is not None:
                    writer.add_scalar("eval/mean_return", mean_return, t)
                    if own:
                        writer.add_scalar("eval/success_rate", success, t)
                progress.set_postfix(R=f"{mean_return:.2f}", success=f"{success:.2f}")
            if t % _LOG_EVERY == 0 or t == args.steps:
                progress.update(t - progress.n)
                if writer is not None:
                    writer.add_scalar("train/epsilon", eps, t)
            if checkpoint is not None and t % args.checkpoint_every == 0 and t < args.steps:
                save_checkpoint(run.state(args), checkpoint)
    finally:
        progress.close()
    if logdir is not None:
        if checkpoint is not None:
            save_checkpoint(run.state(args), checkpoint)
        frame, scenario = (args.frame, SCENARIO) if own else (None, args.env_id)
        export_policy(logdir / POLICY, network, frame=frame, env=env_arguments, scenario=scenario)
    if writer is not None:
        writer.close()
    wall = time.monotonic() - started
    r_global, steps_to_threshold = _native.score_curve(
        steps=args.steps,
        eval_points=args.eval_points,
        reward=[p["reward"] for p in run.curve],
        success=[p["success"] or 0.0 for p in run.curve],
        success_threshold=args.success_threshold,
    )
    result = {
        "steps": run.step,
        "seed": args.seed,
        "env_id": args.env_id,
        "frame": args.frame if own else None,
        "curriculum": args.curriculum,
        "preset": args.preset,
        "device": str(device),
        "loss": args.loss,
        "truncation": args.truncation,
        "metric": args.metric if args.curriculum in ("strategy-3", "strategy-4") else None,
        "n_source": args.n_source if args.curriculum != "none" else 0,
        "r_global": r_global,
        "steps_to_threshold": steps_to_threshold if own else None,
        "final_success_rate": run.curve[-1]["success"],
        "curve": run.curve,
        "episodes": run.episodes,
        "source_steps": run.source_steps,
        "source_episodes": run.source_episodes,
        # Over every process of a resumed run; the rate is this process's own.
        "wall_seconds": run.earlier_seconds + wall,
        "steps_per_second": (run.step - first_step) / wall,
    }
    if logdir is not None:
        with atomic_write(logdir / RESULT, "w") as f:
            f.write(json.dumps(result, indent=1) + "\n")
    return result


def main(argv: Sequence[str] | None = None) -> None:
    """The CLI: trains, prints the result as one JSON line."""
    print(json.dumps(train(parse_args(argv))))


if __name__ == "__main__":
    _cli.run(main)
