"""The deep Q-learner of §8.5.2 (Fig. 8.8, Tab. B.9 of the thesis), one file in cleanrl's manner.

The network of Fig. 8.8 splits s_dist (eq. 8.1) into its continuous part (the six distances)
and its binary part (the one-hot picking location): the six distances go through three fully
connected layers of 256 rectified units, the five one-hot entries are concatenated with the
last layer's features, and a linear head gives one Q-value per action. He-normal weights,
zero biases. Learning is DQN's: experience replay (E = 10⁵ transitions, learning from
E_start = 5·10³ on, one minibatch of 32 per step), a target network copied every τ = 200
steps, Adam with the constant α = 2.5·10⁻⁴, γ = 0.95, ε-greedy exploration with ε decaying
linearly from 1 to 0.1 over 5·10⁵ steps (the defaults are Tab. B.9's). The TD error enters a
Huber loss (``--loss mse`` for the squared error). Episodes cut short by the step limit
bootstrap from their last state; only reaching the goal ends a return.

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

The run writes TensorBoard scalars (``train/loss``, ``train/epsilon``,
``train/episode_return``, ``eval/mean_return``, ``eval/success_rate``) when ``tensorboard`` is
installed, a checkpoint ``DIR/checkpoint.pt`` (written atomically, with the replay buffer, the
optimiser, the environment and every random stream: ``--resume`` continues bit for bit; it
holds the pickled environment, so open only checkpoints you trust), the greedy policy
``DIR/policy/``, and prints one JSON object, also saved as ``DIR/result.json``.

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

import copy
import dataclasses
import json
import math
import os
import pickle
import random
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import tyro
from tqdm import tqdm

# OpenMP threads that spin while they wait starve each other on a busy machine; set before
# torch loads OpenMP.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch
import torch.nn.functional as F
from safetensors.torch import load_file, save
from torch import nn

from scaffolding import _native
from scaffolding._common import atomic_write
from scaffolding.curriculum import METRICS, STRATEGIES, SkillTransfer
from scaffolding.envs import ExtensionOfReachEnv
from scaffolding.vector import ExtensionOfReachVectorEnv

CHECKPOINT = "checkpoint.pt"
RESULT = "result.json"
POLICY = "policy"
POLICY_FORMAT = "scaffolding-policy"
POLICY_VERSION = 1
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


@dataclass
class Args:
    """The arguments of one DQN run (defaults: Tab. B.9 and the protocol of §10.1.1)."""

    steps: int = 500_000
    """learning steps (environment steps, source tasks included)"""
    seed: int = 1
    """seed of every random stream (weights, exploration, replay, environments)"""
    logdir: str | None = None
    """directory for TensorBoard scalars, the checkpoint, the policy and ``result.json``"""
    frame: str = "target-tool-goal"
    """the action set (coordinate frame of the move actions)"""
    curriculum: str = "none"
    """skill-transfer strategy: ``none`` or ``strategy-1`` … ``strategy-4`` (§7.1)"""
    metric: str = "cos"
    """similarity of strategies 3 and 4: ``cos`` (eq. 7.1) or ``pearson`` (eq. 7.2)"""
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
    target_update: int = 200
    """steps between two copies of the network into the target network (τ)"""
    learning_rate: float = 2.5e-4
    """Adam's constant learning rate α"""
    gamma: float = 0.95
    """discount factor γ"""
    epsilon_start: float = 1.0
    """exploration rate ε at the first step"""
    epsilon_end: float = 0.1
    """exploration rate ε from ``epsilon_decay_steps`` on"""
    epsilon_decay_steps: int = 500_000
    """steps over which ε decays linearly (ε-decay stop)"""
    hidden: tuple[int, ...] = (256, 256, 256)
    """units of the fully connected layers on the distances"""
    loss: Literal["huber", "mse"] = "huber"
    """loss of the TD error: Huber (smooth L1) or squared"""
    eval_points: int = 25
    """evaluation points, evenly spaced over the run"""
    eval_episodes: int = 100
    """greedy episodes per evaluation point, played at once"""
    success_threshold: float = 0.8
    """success rate of the steps-to-threshold figure"""
    checkpoint_every: int = 50_000
    """steps between checkpoints (one is always written at the end)"""
    resume: bool = False
    """continue from ``logdir``'s checkpoint if there is one"""
    threads: int = 1
    """torch intra-op threads (0: leave torch's default)"""
    progress: bool = True
    """show a progress bar on standard error"""


#: Fields that may differ between a checkpointed run and its resumption.
_RESUMABLE = {"steps", "resume", "threads", "progress", "logdir", "checkpoint_every"}


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Command-line flags from :class:`Args` (``--batch-size 32``, ``--curriculum
    strategy-3``), parsed by tyro; ``--help`` shows each field's docstring and default."""
    prog = "python -m scaffolding.agents.dqn"
    description = (__doc__ or "").split("\n\n")[0]
    args = tyro.cli(Args, args=argv, prog=prog, description=description)
    problem = check_args(args)
    if problem:
        # argparse's convention for a bad combination of flags: usage error, exit status 2.
        print(f"{prog}: error: {problem}", file=sys.stderr)
        raise SystemExit(2)
    return args


def check_args(args: Args) -> str | None:
    """What is wrong with ``args``, or ``None``."""
    counts = ("steps", "buffer_size", "batch_size", "target_update", "eval_points")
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
    if args.loss not in ("huber", "mse"):
        return f"--loss must be huber or mse, got {args.loss!r}"
    if not (math.isfinite(args.learning_rate) and args.learning_rate > 0):
        return "--learning-rate must be finite and positive"
    unit = ("gamma", "epsilon_start", "epsilon_end", "success_threshold")
    if not all(0 <= getattr(args, n) <= 1 for n in unit):
        return f"{', '.join('--' + n.replace('_', '-') for n in unit)} must lie in [0, 1]"
    if args.resume and args.logdir is None:
        return "--resume needs --logdir"
    return None


# ---------------------------------------------------------------------------------------------
# The network, greedy choices and the exported policy


class QNetwork(nn.Module):
    """Fig. 8.8: the distances through rectified layers, the one-hot location joined to the
    last layer's features, a linear head with one Q-value per action."""

    def __init__(self, n_actions: int, hidden: Sequence[int] = (256, 256, 256)) -> None:
        super().__init__()
        widths = [CONTINUOUS, *hidden]
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths, widths[1:]))
        self.head = nn.Linear(widths[-1] + ONE_HOT, n_actions)
        for name, p in self.named_parameters():
            if name.endswith("bias"):
                nn.init.zeros_(p)
            else:
                nn.init.kaiming_normal_(p, nonlinearity="relu")

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Q-values ``(B, n_actions)`` of observations s_dist ``(B, 11)``."""
        h = obs[:, :CONTINUOUS]
        for layer in self.hidden:
            h = F.relu(layer(h))
        q: torch.Tensor = self.head(torch.cat([h, obs[:, CONTINUOUS:]], dim=1))
        return q


def _allowed(mask: torch.Tensor) -> torch.Tensor:
    """The mask with every action allowed in the rows that allow none (dead ends)."""
    return mask | ~mask.any(dim=1, keepdim=True)


def masked_argmax(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The greedy actions ``(B,)``: the best allowed action of each row, ties to the lowest
    index; in a dead end the best of all."""
    return q.masked_fill(~_allowed(mask), -math.inf).argmax(dim=1)


def masked_max(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """max over the allowed actions of each row ``(B,)`` (over all in a dead end)."""
    return q.masked_fill(~_allowed(mask), -math.inf).amax(dim=1)


def td_target(
    reward: torch.Tensor,
    terminated: torch.Tensor,
    next_q: torch.Tensor,
    next_mask: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """r + γ·max_{a′ ∈ A(s′)} Q⁻(s′, a′), without the bootstrap where the episode terminated."""
    return reward + gamma * (~terminated).to(reward.dtype) * masked_max(next_q, next_mask)


def export_policy(
    directory: str | os.PathLike[str],
    network: QNetwork,
    *,
    frame: str,
    env: dict[str, Any],
) -> Path:
    """Writes ``directory/model.safetensors`` and ``directory/card.json`` (the format of the
    module docs), each atomically; returns ``directory``."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().to(torch.float32).contiguous() for k, v in network.state_dict().items()}
    n_actions = network.head.out_features
    card = {
        "format": POLICY_FORMAT,
        "version": POLICY_VERSION,
        "architecture": "dqn",
        "scenario": SCENARIO,
        "frame": frame,
        "env": env,
        "observation": {
            "kind": "distance",
            "size": CONTINUOUS + ONE_HOT,
            "continuous": CONTINUOUS,
            "one_hot": ONE_HOT,
        },
        "hidden": [layer.out_features for layer in network.hidden],
        "n_actions": n_actions,
        "actions": list(ACTIONS[:n_actions]),
    }
    with atomic_write(out / "model.safetensors") as f:
        f.write(save(tensors))
    with atomic_write(out / "card.json", "w") as f:
        f.write(json.dumps(card, indent=1) + "\n")
    return out


class PolicyError(ValueError):
    """A policy directory that is not one :func:`export_policy` writes."""


def load_policy(directory: str | os.PathLike[str]) -> tuple[QNetwork, dict[str, Any]]:
    """The network and card of a policy written by :func:`export_policy`."""
    path = Path(directory)
    try:
        card: dict[str, Any] = json.loads((path / "card.json").read_text(encoding="utf-8"))
        tensors = load_file(path / "model.safetensors")
    except (OSError, ValueError) as e:
        raise PolicyError(f"{path} is not a readable policy directory: {e}") from e
    if (card.get("format"), card.get("version"), card.get("architecture")) != (
        POLICY_FORMAT,
        POLICY_VERSION,
        "dqn",
    ):
        raise PolicyError(f"{path}: not a {POLICY_FORMAT} version {POLICY_VERSION} dqn card")
    try:
        network = QNetwork(int(card["n_actions"]), [int(h) for h in card["hidden"]])
        network.load_state_dict(tensors)
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        raise PolicyError(f"{path}: the weights do not match the card: {e}") from e
    return network, card
