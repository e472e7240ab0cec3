"""The recurrent attention asynchronous advantage actor-critic (RAA3C, §5.1 and §11 of the
thesis), one file in cleanrl's manner.

The agent never sees the whole image. Per environment step it takes ``--glimpses`` S glimpses
of the 84 × 84 agent image (§8.3.2: inverted grayscale, byte / 255): a 10 × 10 patch and a
2× coarser one (20 × 20, averaged 2 × 2 to 10 × 10) around the same centre. The *glimpse
network* maps the 200 pixels and the location through 256-unit layers each, concatenates them
and applies two 512-unit layers; the *memory network* is three LSTM cells (512, 128, 64 units)
fed by one another through ReLUs and started from zeros at every step; the *actor-critic
network* reads LSTM 2 (softmax over the allowed actions A(s), and the value V̂); the
*location network* reads LSTM 3 (a 64-unit layer, then μ by tanh and σ by softplus) and draws
the next glimpse's location; the *context network* (the whole image averaged down to
``--context-size``², one 64-unit layer) sets the initial state (h and c) of LSTM 3 (or, with
``--context-init``, of LSTM 1 or 2, with as many units). The first glimpse of each step is at
a uniformly random location. Every layer is ReLU unless said otherwise; weights He-normal,
biases 0.01 (Tab. B.10).

Locations ``(u, v)`` ∈ [-1, 1]² are the network's; glimpse centres are the image points
``col = (1 + η·u)/2 · 84`` and ``row = (1 − η·v)/2 · 84`` (the transformation of §5.1, v
pointing up as the thesis' origin at the bottom left, so ``(u, v)`` is the world point
``15·η·(u, v)``), with the range factor η = ``--eta``. A patch of even size k at a centre
``(col, row)`` covers the pixels ``round(col − k/2) + [0, k)`` and likewise for rows; pixels
outside the image read 0 (empty space), so a patch beyond the border is partly or wholly 0.
The location is drawn from the Gaussian N(μ, σ²) restricted to [-1, 1]² — the truncated
normal, which is what redrawing until inside gives — sampled exactly by its inverse
distribution function; its log-density ``log N(x; μ, σ) − log(Φ(b) − Φ(a))`` per coordinate
is the one REINFORCE differentiates (the eligibilities ζ_μ, ζ_σ of eq. 2.17/2.18 plus the
normaliser's term).

Training (§5.1.1, eq. 5.1): each worker acts in its own environment and stores
``(s_t, A(s_t), x_t,1:S, a_t, r_t)`` in an experience buffer of N_EB = 8 transitions; when it
is full or the episode ends the worker recomputes the forward pass of the stored images at the
stored glimpse locations (so the log-probabilities are those of the locations that chose the
action) and minimises

    Σ_t −A_t·[log π(a_t|s_t) + β·Σ_s log p(x_t,s)] + (R_t − V̂(s_t))²,

with A_t by generalised advantage estimation (γ, λ = ``--gae-lambda``) and R_t the n-step
return bootstrapped with V̂(s_t+n) when the buffer ends before the episode (also at the
100-step truncation, which the image does not show). The location term's gradient flows
through the location network, LSTM 3 and the context network and stops there (LSTM 3 reads a
detached LSTM 2), as §5.1 says. The gradient of the worker's copy is applied to the master
model in shared memory by Adam whose whole state — both moments and the step count of every
parameter — is in shared memory too (:class:`SharedAdam`). Workers copy the master every τ =
10 episodes; the learning rate is α = max(α_min, α0·δ^⌊e/T⌋) with e the episodes finished by
all workers (Tab. B.10: α0 = 10⁻⁵, δ = 0.99, T = 5, α_min = 10⁻⁸, γ = 0.99, β = 1, 8
workers). Workers are processes started with ``spawn`` (fresh interpreters: safe with torch's
and the native extension's thread pools), one torch thread each. ``--random-locations`` is
π_rloc of Tab. 11.1: every glimpse uniformly random and the location term dropped (β = 0;
§11.1 calls this weight η, but describes eq. 5.1's β).

    python -m scaffolding.agents.raa3c --episodes 8000 --glimpses 6 --seed 1 --logdir DIR
    python -m scaffolding.agents.raa3c --play DIR --video out.mp4

The environment is ``scaffolding/ToolCentered-v0`` (§8.4, §11) in the Target-Tool-Goal
frame with ``obs="image"``, ``normalize_image=True``, r_goal = 1, the contact reward (0.1
once per episode), 100-step episodes and the action noise 0.1 of §8.4. ⟨R⟩ is evaluated by
the coordinating process every ``--eval-every`` episodes (and before the first) on
``--eval-episodes`` episodes of the current stochastic policy, always the same start tasks
(§11.1: 100 episodes at 11 points of 8000). A run writes TensorBoard scalars (``eval/*``,
``train/*``, ``loss/*``) when ``tensorboard`` is installed, a checkpoint ``DIR/checkpoint.pt``
(atomically; the master model, the shared Adam state with its step counts, the episode count,
the curve), the policy ``DIR/policy/`` and ``DIR/result.json``, and prints the result as one
JSON object. ``--resume`` continues from the checkpoint with the master model and optimiser
exactly as saved. Every training episode's random streams (its start task, its actions and
glimpses) derive from (seed, episode number), and the workers pause at each checkpoint until
it is written, so that the checkpoint holds the model after exactly its episodes and every
worker starts the next ones from it. With one worker a run is therefore reproducible bit for
bit, and a killed run resumed from its checkpoint ends with the parameters of an uninterrupted
one; with several, the interleaving of their updates is the operating system's, and so is the
run (neither is the thesis' reproducible).

The policy is ``DIR/policy/model.safetensors`` and ``DIR/policy/card.json``. The card holds
``"format": "scaffolding-policy"``, ``"version": 1``, ``"architecture": "raa3c"``, the
environment (scenario, frame, arguments), the observation (``[84, 84, 1]``, float32 in
[0, 1]), the hyper-parameters that rebuild the network (``glimpses``, ``glimpse_size``,
``coarse_factor``, ``eta``, ``context_size`` (0: none), ``context_init`` (1–3),
``random_locations``, ``sigma_min``, the layer widths) and every tensor's shape. The tensors
(float32, ``Linear`` weights ``(out, in)``; LSTM cells as ``torch.nn.LSTMCell``: gates in the
order input, forget, cell, output, ``h' = LSTM(x, (h, c))``):

* ``glimpse.patch.weight/bias`` (256, 200): the two patches, fine then coarse, each row-major;
* ``glimpse.where.weight/bias`` (256, 2): the location ``(u, v)``;
* ``glimpse.merge.0.weight/bias`` (512, 512) on ``[patch, where]``, ``glimpse.merge.2.*``
  (512, 512);
* ``lstm1.*`` (input 512, hidden 512), ``lstm2.*`` (128, 128 on ReLU(h1)), ``lstm3.*`` (64 on
  ReLU(h2)): ``weight_ih``, ``weight_hh``, ``bias_ih``, ``bias_hh``;
* ``context.weight/bias`` (units of the LSTM it starts, ``context_size``²), absent without
  a context network;
* ``location.hidden.*`` (64, 64) on ReLU(h3), ``location.mu.*`` (2, 64) then tanh,
  ``location.sigma.*`` (2, 64) then ``softplus + sigma_min``;
* ``policy.weight/bias`` (actions, 128) and ``value.weight/bias`` (1, 128) on ReLU(h2).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import multiprocessing
import os
import queue
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as F
from torch import nn

from scaffolding import _cli
from scaffolding._common import atomic_write
from scaffolding._native import CheckpointError, ScaffoldingError
from scaffolding.agents.checkpoints import load_checkpoint, save_checkpoint
from scaffolding.agents.finite import check_finite
from scaffolding.agents.policies import FORMAT, VERSION, PolicyError, read_policy

CHECKPOINT = "checkpoint.pt"
RESULT = "result.json"
POLICY = "policy"
ENV_ID = "scaffolding/ToolCentered-v0"
IMAGE = 84
GLIMPSE = 10
COARSE = 2
LSTM_UNITS = (512, 128, 64)
GLIMPSE_UNITS = (256, 512)
LOCATION_UNITS = 64
CONTEXT_SIZES = ("10", "20", "40", "none")


@dataclass
class Args:
    """The arguments of one RAA3C run (defaults: Tab. B.10 and §11.1)."""

    episodes: int = 8000
    """training episodes, summed over the workers"""
    glimpses: int = 6
    """glimpses per environment step (the first at a random location)"""
    seed: int = 1
    """seed of every random stream (weights, workers, evaluation)"""
    logdir: str | None = None
    """directory for TensorBoard scalars, the checkpoint, the policy and result.json"""
    workers: int = 8
    """asynchronous workers, each a process with one torch thread"""
    random_locations: bool = False
    """every glimpse at a uniformly random location, no location loss (π_rloc)"""
    context_size: Literal["10", "20", "40", "none"] = "40"
    """side of the downscaled image the context network reads, or none (zero state)"""
    context_init: Literal["lstm1", "lstm2", "lstm3"] = "lstm3"
    """the LSTM whose initial state the context network sets"""
    eta: float = 0.8
    """range factor η of the glimpse locations (§5.1; the thesis gives no value: 0.8 covers
    the interaction range, radius 10 of 15, and keeps the eye off the walls)"""
    learning_rate: float = 1e-5
    """initial learning rate α0"""
    lr_decay: float = 0.99
    """learning rate decay factor δ, applied every lr_decay_episodes episodes"""
    lr_decay_episodes: int = 5
    """episodes T between two decays of the learning rate"""
    lr_min: float = 1e-8
    """lower bound α_min of the learning rate"""
    gamma: float = 0.99
    """discount factor γ"""
    gae_lambda: float = 0.95
    """λ of generalised advantage estimation (the thesis gives no value; 1: n-step returns)"""
    beta: float = 1.0
    """weight β of the location policy's term in eq. 5.1"""
    entropy: float = 0.0
    """weight of an entropy bonus on the action policy (not in eq. 5.1: 0)"""
    buffer: int = 8
    """experience buffer N_EB: transitions per update"""
    sync_every: int = 10
    """episodes τ between two copies of the master model into a worker"""
    sigma_min: float = 0.01
    """added to the softplus of σ: ζ_μ grows as 1/σ², a floor keeps it finite"""
    eval_every: int = 800
    """training episodes between two evaluations of ⟨R⟩ (and one before training)"""
    eval_episodes: int = 100
    """episodes per evaluation"""
    window: int = 100
    """training episodes per window of the logged training ⟨R⟩"""
    checkpoint_every: int = 200
    """training episodes between checkpoints (one is always written at the end)"""
    resume: bool = False
    """continue from logdir's checkpoint if there is one"""
    force: bool = False
    """start afresh in a logdir that holds an earlier run's checkpoint, result or policy"""
    progress: bool = True
    """show a progress bar on standard error"""
    play: str | None = None
    """instead of training: run the policy of this run directory (or its policy/)"""
    video: str | None = None
    """with --play: the MP4 or GIF to write (a PNG strip of the first step beside it)"""
    play_episodes: int = 1
    """with --play: episodes to show"""


#: Fields that may differ between a checkpointed run and its resumption.
_RESUMABLE = {
    "episodes",
    "resume",
    "force",
    "workers",
    "progress",
    "logdir",
    "checkpoint_every",
    "play",
    "video",
    "play_episodes",
}


#: What a checkpoint holds (:func:`_state`).
_CHECKPOINT_KEYS = ("args", "episodes", "curve", "windows", "pending", "model", "optimizer")


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Command-line flags from :class:`Args` (``--glimpses 3``, ``--random-locations``),
    parsed by tyro; ``--help`` shows each field's docstring and default. A bad value or
    combination raises :class:`scaffolding._cli.UsageError`, and so does a ``--logdir`` that
    cannot take the run (see :func:`scaffolding._cli.check_logdir`)."""
    args = _cli.parse(Args, argv, module="scaffolding.agents.raa3c", doc=__doc__, check=check_args)
    if args.logdir is not None and args.play is None:
        outputs = (CHECKPOINT, RESULT, POLICY)
        _cli.check_logdir(Path(args.logdir), outputs, force=args.force, resume=args.resume)
    if args.video is not None:
        # Both files, before the playback: a video and the PNG strip beside it.
        video = Path(args.video)
        _cli.check_output(video, VIDEO_SUFFIXES, force=args.force, flag="--video")
        _cli.check_output(video.with_suffix(".png"), (".png",), force=args.force, flag="--video")
    return args


def check_args(args: Args) -> str | None:
    """What is wrong with ``args``, or ``None``."""
    counts = ("episodes", "glimpses", "workers", "lr_decay_episodes", "buffer", "sync_every")
    for name in (*counts, "eval_every", "eval_episodes", "window", "checkpoint_every"):
        if getattr(args, name) < 1:
            return f"--{name.replace('_', '-')} must be at least 1"
    reals = ("learning_rate", "lr_decay", "lr_min", "beta", "entropy", "sigma_min")
    if not all(math.isfinite(getattr(args, n)) and getattr(args, n) >= 0 for n in reals):
        return f"{', '.join('--' + n.replace('_', '-') for n in reals)} must be finite and ≥ 0"
    if not (0 <= args.gamma <= 1 and 0 <= args.gae_lambda <= 1):
        return "--gamma and --gae-lambda must lie in [0, 1]"
    if not 0 < args.eta <= 1:
        return f"--eta must lie in (0, 1], got {args.eta}"
    if args.context_size not in CONTEXT_SIZES:
        return f"--context-size must be one of {', '.join(CONTEXT_SIZES)}"
    if args.context_init not in ("lstm1", "lstm2", "lstm3"):
        return "--context-init must be lstm1, lstm2 or lstm3"
    if args.resume and args.logdir is None:
        return "--resume needs --logdir"
    if args.video is not None and args.play is None:
        return "--video needs --play"
    if args.play_episodes < 1:
        return "--play-episodes must be at least 1"
    return None


def make_env(render: bool = False) -> gym.Env[Any, Any]:
    """The §11 task: Tool-Centered, Target-Tool-Goal frame, normalised image, r_goal = 1, the
    contact reward, 100 steps (the action noise 0.1 is the world's default)."""
    return gym.make(
        ENV_ID,
        frame="target-tool-goal",
        obs="image",
        normalize_image=True,
        goal_reward=1.0,
        contact_reward=True,
        max_steps=100,
        render_mode="rgb_array" if render else None,
    )


# ---------------------------------------------------------------------------------------------
# Glimpses and the location distribution


def glimpse_centres(location: torch.Tensor, eta: float) -> torch.Tensor:
    """Locations ``(B, 2)`` ``(u, v)`` → image points ``(B, 2)`` ``(col, row)`` (§5.1)."""
    u, v = location[:, 0], location[:, 1]
    return torch.stack([(1 + eta * u) / 2 * IMAGE, (1 - eta * v) / 2 * IMAGE], dim=1)


def extract_patch(images: torch.Tensor, centres: torch.Tensor, size: int) -> torch.Tensor:
    """The ``size`` × ``size`` pixels ``(B, size, size)`` of ``images`` ``(B, H, W)`` around
    ``centres`` ``(B, 2)`` ``(col, row)``: columns ``round(col − size/2) + [0, size)``, rows
    likewise; pixels outside the image are 0."""
    batch, height, width = images.shape
    offsets = torch.arange(size)
    start = torch.round(centres - size / 2).to(torch.int64)
    cols = start[:, 0:1] + offsets
    rows = start[:, 1:2] + offsets
    inside = ((rows >= 0) & (rows < height))[:, :, None] & ((cols >= 0) & (cols < width))[:, None]
    pixels = images[
        torch.arange(batch)[:, None, None],
        rows.clamp(0, height - 1)[:, :, None],
        cols.clamp(0, width - 1)[:, None, :],
    ]
    return pixels * inside


def glimpse(images: torch.Tensor, location: torch.Tensor, eta: float) -> torch.Tensor:
    """The glimpse vector ``(B, 200)``: the 10 × 10 patch at ``location`` and the 20 × 20
    patch averaged 2 × 2 to 10 × 10, each flattened row-major."""
    centres = glimpse_centres(location, eta)
    fine = extract_patch(images, centres, GLIMPSE)
    coarse = F.avg_pool2d(extract_patch(images, centres, GLIMPSE * COARSE)[:, None], COARSE)
    return torch.cat([fine.flatten(1), coarse.flatten(1)], dim=1)


def _interval(mu: torch.Tensor, sigma: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Φ at the standardised ends of [-1, 1]."""
    return torch.special.ndtr((-1 - mu) / sigma), torch.special.ndtr((1 - mu) / sigma)


def sample_location(
    mu: torch.Tensor, sigma: torch.Tensor, generator: torch.Generator
) -> torch.Tensor:
    """A draw from N(μ, σ²) restricted to [-1, 1] per coordinate, by the inverse distribution
    function (exactly what redrawing until inside gives)."""
    low, high = _interval(mu, sigma)
    p = low + torch.rand(mu.shape, generator=generator) * (high - low)
    x: torch.Tensor = (mu + sigma * torch.special.ndtri(p)).clamp(-1.0, 1.0)
    return x


def location_log_prob(x: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """Log-density of the restricted Gaussian at ``x``, per coordinate."""
    low, high = _interval(mu, sigma)
    normal = -((x - mu) ** 2) / (2 * sigma**2) - torch.log(sigma) - 0.5 * math.log(2 * math.pi)
    return normal - torch.log((high - low).clamp(min=1e-30))


def uniform_location(batch: int, generator: torch.Generator) -> torch.Tensor:
    """Uniform locations in [-1, 1]²."""
    return torch.rand(batch, 2, generator=generator) * 2.0 - 1.0


# ---------------------------------------------------------------------------------------------
# The networks


@dataclass(frozen=True)
class Shape:
    """What rebuilds a network: the card's hyper-parameters."""

    n_actions: int
    glimpses: int
    eta: float
    context_size: int
    """side of the context image, 0 without a context network"""
    context_init: int
    """1, 2 or 3: the LSTM the context network starts"""
    random_locations: bool
    sigma_min: float

    @staticmethod
    def of(args: Args, n_actions: int) -> Shape:
        """The shape of the network ``args`` train."""
        size = 0 if args.context_size == "none" else int(args.context_size)
        return Shape(
            n_actions,
            args.glimpses,
            args.eta,
            size,
            int(args.context_init[-1]),
            args.random_locations,
            args.sigma_min,
        )


class GlimpseNetwork(nn.Module):
    """Patches (200) and location (2), each through 256 units, concatenated, two 512 layers."""

    def __init__(self) -> None:
        super().__init__()
        wide, deep = GLIMPSE_UNITS
        self.patch = nn.Linear(2 * GLIMPSE * GLIMPSE, wide)
        self.where = nn.Linear(2, wide)
        self.merge = nn.Sequential(
            nn.Linear(2 * wide, deep), nn.ReLU(), nn.Linear(deep, deep), nn.ReLU()
        )

    def forward(self, patches: torch.Tensor, location: torch.Tensor) -> torch.Tensor:
        """Features ``(B, 512)``."""
        both = torch.cat([F.relu(self.patch(patches)), F.relu(self.where(location))], dim=1)
        out: torch.Tensor = self.merge(both)
        return out


class LocationNetwork(nn.Module):
    """A 64-unit layer, then μ by tanh and σ by softplus (plus ``sigma_min``)."""

    def __init__(self, sigma_min: float) -> None:
        super().__init__()
        self.hidden = nn.Linear(LSTM_UNITS[2], LOCATION_UNITS)
        self.mu = nn.Linear(LOCATION_UNITS, 2)
        self.sigma = nn.Linear(LOCATION_UNITS, 2)
        self.sigma_min = sigma_min

    def forward(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and standard deviation ``(B, 2)`` each of the next location."""
        x = F.relu(self.hidden(F.relu(h)))
        return torch.tanh(self.mu(x)), F.softplus(self.sigma(x)) + self.sigma_min


_State = tuple[torch.Tensor, torch.Tensor] | None
"""An LSTM's (h, c), ``None`` when zero."""


def _project(cell: nn.LSTMCell, inputs: torch.Tensor) -> torch.Tensor:
    """The input's part of ``cell``'s gates, both biases included."""
    return F.linear(inputs, cell.weight_ih, cell.bias_ih + cell.bias_hh)


def _lstm_step(
    cell: nn.LSTMCell, projected: torch.Tensor, state: _State
) -> tuple[torch.Tensor, torch.Tensor]:
    """``cell``'s step (gates i, f, g, o, as :class:`torch.nn.LSTMCell`) from its
    :func:`_project`-ed input; a zero state's products are skipped."""
    gates = projected if state is None else projected + F.linear(state[0], cell.weight_hh)
    i, f, g, o = gates.chunk(4, dim=1)
    c = torch.sigmoid(i) * torch.tanh(g)
    if state is not None:
        c = c + torch.sigmoid(f) * state[1]
    return torch.sigmoid(o) * torch.tanh(c), c


def _lstm_layer(cell: nn.LSTMCell, inputs: torch.Tensor, state: _State, steps: int) -> torch.Tensor:
    """``cell``'s outputs h over ``steps`` glimpses of ``inputs`` (rows glimpse-major)."""
    outputs = []
    for projected in _project(cell, inputs).chunk(steps):
        state = _lstm_step(cell, projected, state)
        outputs.append(state[0])
    return torch.cat(outputs)


@dataclass
class Forward:
    """One forward pass over a batch of images."""

    logits: torch.Tensor
    """masked action logits (B, actions) (−inf where not allowed)"""
    value: torch.Tensor
    """V̂ (B,)"""
    locations: torch.Tensor
    """the glimpse locations (B, S, 2)"""
    location_log_prob: torch.Tensor
    """Σ_s log p(x_s) (B,) over the drawn locations (0 with random locations)"""
    sigma: torch.Tensor
    """mean σ of the drawn locations (B,) (0 with random locations or one glimpse)"""


class RAA3C(nn.Module):
    """Glimpse, memory, context, location and actor-critic networks (Fig. 5.1)."""

    def __init__(self, shape: Shape) -> None:
        super().__init__()
        self.shape = shape
        self.glimpse = GlimpseNetwork()
        self.lstm1 = nn.LSTMCell(GLIMPSE_UNITS[1], LSTM_UNITS[0])
        self.lstm2 = nn.LSTMCell(LSTM_UNITS[0], LSTM_UNITS[1])
        self.lstm3 = nn.LSTMCell(LSTM_UNITS[1], LSTM_UNITS[2])
        if shape.context_size:
            units = LSTM_UNITS[shape.context_init - 1]
            self.context: nn.Linear | None = nn.Linear(shape.context_size**2, units)
        else:
            self.context = None
        self.location = LocationNetwork(shape.sigma_min)
        self.policy = nn.Linear(LSTM_UNITS[1], shape.n_actions)
        self.value = nn.Linear(LSTM_UNITS[1], 1)
        for name, p in self.named_parameters():
            if "bias" in name:
                nn.init.constant_(p, 0.01)
            else:
                nn.init.kaiming_normal_(p, nonlinearity="relu")

    def forward(
        self,
        images: torch.Tensor,
        masks: torch.Tensor,
        generator: torch.Generator,
        locations: torch.Tensor | None = None,
    ) -> Forward:
        """Glimpses over ``images`` ``(B, 84, 84)``, then the policy over the allowed actions
        ``masks`` ``(B, actions)`` (all of them where none is allowed) and the value. The
        locations are drawn (the first uniformly) unless ``locations`` ``(B, S, 2)`` gives
        them; their log-probabilities are those of the distribution they are drawn from."""
        if locations is None:
            top, locations, log_prob, sigma = self._act(images, generator)
        else:
            top, log_prob, sigma = self._replay(images, locations)
        allowed = masks | ~masks.any(dim=1, keepdim=True)
        return Forward(
            self.policy(top).masked_fill(~allowed, -math.inf),
            self.value(top).squeeze(1),
            locations,
            log_prob,
            sigma,
        )

    def _starts(self, images: torch.Tensor) -> list[_State]:
        """Each LSTM's state before the first glimpse: the context network's output for the
        one it starts, zero (``None``) for the others."""
        states: list[_State] = [None, None, None]
        if self.context is not None:
            small = F.adaptive_avg_pool2d(images[:, None], self.shape.context_size)
            start = F.relu(self.context(small.flatten(1)))
            states[self.shape.context_init - 1] = (start, start)
        return states

    def _act(
        self, images: torch.Tensor, generator: torch.Generator
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """The glimpses one after the other, each location drawn from LSTM 3's state after
        the previous glimpse: LSTM 2's last features (after the ReLU), the locations
        ``(B, S, 2)``, Σ log p and the mean σ."""
        batch = images.shape[0]
        states = self._starts(images)
        drawn = [uniform_location(batch, generator)]
        log_prob, sigmas = images.new_zeros(batch), []
        for s in range(self.shape.glimpses):
            features = self.glimpse(glimpse(images, drawn[s], self.shape.eta), drawn[s])
            h1, c1 = _lstm_step(self.lstm1, _project(self.lstm1, features), states[0])
            h2, c2 = _lstm_step(self.lstm2, _project(self.lstm2, F.relu(h1)), states[1])
            states[0], states[1] = (h1, c1), (h2, c2)
            if s + 1 == self.shape.glimpses:
                break
            if self.shape.random_locations:
                drawn.append(uniform_location(batch, generator))
                continue
            # The location loss stops after LSTM 3: it reads LSTM 2 detached.
            h3, c3 = _lstm_step(self.lstm3, _project(self.lstm3, F.relu(h2).detach()), states[2])
            states[2] = (h3, c3)
            mu, sigma = self.location(h3)
            drawn.append(sample_location(mu.detach(), sigma.detach(), generator))
            log_prob = log_prob + location_log_prob(drawn[-1], mu, sigma).sum(1)
            sigmas.append(sigma.detach().mean(1))
        sigma_mean = torch.stack(sigmas).mean(0) if sigmas else images.new_zeros(batch)
        return F.relu(h2), torch.stack(drawn, dim=1), log_prob, sigma_mean

    def _replay(
        self, images: torch.Tensor, locations: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:meth:`_act`'s function at the given locations, computed layer by layer: with every
        location known, the glimpse network, each LSTM's input product and the location
        network run once over all glimpses (rows glimpse-major), and only the recurrent
        products go glimpse by glimpse."""
        batch, glimpses = images.shape[0], self.shape.glimpses
        starts = self._starts(images)
        rows = locations.transpose(0, 1).flatten(0, 1)
        patches = torch.cat(
            [glimpse(images, locations[:, s], self.shape.eta) for s in range(glimpses)]
        )
        h1 = _lstm_layer(self.lstm1, self.glimpse(patches, rows), starts[0], glimpses)
        h2 = F.relu(_lstm_layer(self.lstm2, F.relu(h1), starts[1], glimpses))
        top = h2[-batch:]
        if self.shape.random_locations or glimpses == 1:
            return top, images.new_zeros(batch), images.new_zeros(batch)
        # Glimpse s's LSTM 3 state places glimpse s + 1; the last glimpse places none.
        h3 = _lstm_layer(self.lstm3, h2[:-batch].detach(), starts[2], glimpses - 1)
        mu, sigma = self.location(h3)
        log_prob = location_log_prob(rows[batch:], mu, sigma).sum(1)
        return (
            top,
            log_prob.view(glimpses - 1, batch).sum(0),
            sigma.detach().view(glimpses - 1, batch, 2).mean((0, 2)),
        )


# ---------------------------------------------------------------------------------------------
# The hybrid loss


def advantages_and_returns(
    rewards: torch.Tensor, values: torch.Tensor, bootstrap: float, gamma: float, lam: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """GAE advantages A_t and n-step returns R_t ``(n,)`` of one buffer, bootstrapped with
    V̂(s_t+n) = ``bootstrap`` (0 after a terminal state)."""
    n = len(rewards)
    advantages = torch.zeros(n)
    returns = torch.zeros(n)
    gae, ret, next_value = 0.0, bootstrap, bootstrap
    for t in reversed(range(n)):
        delta = float(rewards[t]) + gamma * next_value - float(values[t])
        gae = delta + gamma * lam * gae
        ret = float(rewards[t]) + gamma * ret
        advantages[t], returns[t] = gae, ret
        next_value = float(values[t])
    return advantages, returns


@dataclass
class Losses:
    """The parts of eq. 5.1 for one buffer (summed over its transitions)."""

    policy: torch.Tensor
    location: torch.Tensor
    value: torch.Tensor
    entropy: torch.Tensor
    """mean entropy of the action policy"""

    def total(self, entropy_weight: float) -> torch.Tensor:
        """What the optimiser minimises."""
        return self.policy + self.location + self.value - entropy_weight * self.entropy


def hybrid_loss(
    out: Forward,
    actions: torch.Tensor,
    rewards: torch.Tensor,
    bootstrap: float,
    args: Args,
) -> Losses:
    """Eq. 5.1 on one buffer: −A·(log π + β·Σ log p(x)) and the squared n-step error."""
    advantages, returns = advantages_and_returns(
        rewards, out.value.detach(), bootstrap, args.gamma, args.gae_lambda
    )
    log_pi = torch.log_softmax(out.logits, dim=1)
    chosen = log_pi.gather(1, actions[:, None]).squeeze(1)
    probs = log_pi.exp()
    entropy = -(probs * log_pi.masked_fill(probs == 0, 0.0)).sum(1).mean()
    beta = 0.0 if args.random_locations else args.beta
    return Losses(
        policy=-(advantages * chosen).sum(),
        location=-(beta * advantages * out.location_log_prob).sum(),
        value=((returns - out.value) ** 2).sum(),
        entropy=entropy,
    )


def learning_rate(args: Args, episodes: int) -> float:
    """α after ``episodes`` finished episodes: max(α_min, α0·δ^⌊e/T⌋)."""
    decays = episodes // args.lr_decay_episodes
    return max(args.lr_min, args.learning_rate * args.lr_decay**decays)


class SharedAdam(torch.optim.Adam):
    """Adam whose whole state — both moment estimates and the step count of every parameter —
    is created at once in shared memory, so that every worker's step updates one state. The
    fused implementation updates it in place, as the others do, four times faster on the CPU."""

    def __init__(self, params: Any, lr: float) -> None:
        super().__init__(params, lr=lr, fused=True)
        for group in self.param_groups:
            for p in group["params"]:
                state = {
                    "step": torch.zeros((), dtype=torch.float32),
                    "exp_avg": torch.zeros_like(p),
                    "exp_avg_sq": torch.zeros_like(p),
                }
                for tensor in state.values():
                    tensor.share_memory_()  # type: ignore[no-untyped-call, unused-ignore]
                self.state[p] = state

    def restore(self, saved: dict[str, Any]) -> None:
        """Copies a ``state_dict()`` into the shared state in place."""
        params = [p for group in self.param_groups for p in group["params"]]
        if len(saved["state"]) != len(params):
            raise ValueError("the optimiser state has another number of parameters")
        for index, p in enumerate(params):
            for key, tensor in self.state[p].items():
                tensor.copy_(saved["state"][index][key])


# ---------------------------------------------------------------------------------------------
# Acting and evaluating


def image_tensor(obs: npt.NDArray[np.float32]) -> torch.Tensor:
    """An observation ``(84, 84, 1)`` → ``(1, 84, 84)``."""
    return torch.from_numpy(np.ascontiguousarray(obs[..., 0], dtype=np.float32))[None]


def mask_tensor(info: dict[str, Any]) -> torch.Tensor:
    """``info["action_mask"]`` → ``(1, actions)``."""
    return torch.from_numpy(np.asarray(info["action_mask"], dtype=np.bool_))[None]


def sample_action(logits: torch.Tensor, generator: torch.Generator) -> int:
    """An action drawn from the softmax of one row of logits."""
    probs = torch.softmax(logits[0], dim=0)
    return int(torch.multinomial(probs, 1, generator=generator))


def evaluate(
    model: RAA3C, episodes: int, seed: Sequence[int]
) -> tuple[list[float], list[bool], list[int]]:
    """Returns, successes and lengths of ``episodes`` episodes of the stochastic policy. The
    streams derive from ``seed`` alone: every evaluation of a run sees the same start tasks."""
    rng = np.random.default_rng(list(seed))
    generator = torch.Generator().manual_seed(int(rng.integers(2**63)))
    env = make_env()
    returns, successes, lengths = [], [], []
    with torch.no_grad():
        obs, info = env.reset(seed=int(rng.integers(2**31)))
        for _ in range(episodes):
            total, steps, terminated, truncated = 0.0, 0, False, False
            while not (terminated or truncated):
                out = model(image_tensor(obs), mask_tensor(info), generator)
                obs, reward, terminated, truncated, info = env.step(
                    sample_action(out.logits, generator)
                )
                total += float(reward)
                steps += 1
            returns.append(total)
            successes.append(bool(terminated))
            lengths.append(steps)
            obs, info = env.reset()
    env.close()
    return returns, successes, lengths


# ---------------------------------------------------------------------------------------------
# The workers


@dataclass
class Shared:
    """What the coordinator and the workers share."""

    model: RAA3C
    optimizer: SharedAdam
    lock: Any
    """held while the master model or the optimiser is read or written"""
    started: Any
    """episodes claimed (a multiprocessing.Value)"""
    finished: Any
    """episodes finished"""
    env_steps: Any
    """environment steps taken in training"""
    saved: Any
    """episodes the last checkpoint holds: a worker claims the episode after a checkpoint's
    last only once the checkpoint is written"""
    messages: Any
    """a queue of the workers' reports to the coordinator"""


def _worker(rank: int, args: Args, shared: Shared) -> None:
    """One asynchronous worker: claims episodes until ``args.episodes`` are claimed (or the
    coordinator is gone). The package's own errors reach the coordinator as themselves."""
    try:
        torch.set_num_threads(1)
        _work(rank, args, shared)
        shared.messages.put(("done", rank, None))
    except BaseException as error:
        own = error if isinstance(error, ScaffoldingError) else None
        shared.messages.put(("error", rank, (own, traceback.format_exc())))
        raise


def _work(rank: int, args: Args, shared: Shared) -> None:
    env = make_env()
    local = RAA3C(shared.model.shape)
    since_sync = args.sync_every
    while (claimed := _claim(args, shared)) is not None:
        episode, after_checkpoint = claimed
        if since_sync >= args.sync_every or after_checkpoint:
            with _locked(shared):
                local.load_state_dict(shared.model.state_dict())
            since_sync = 0
        since_sync += 1
        rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(1, episode)))
        generator = torch.Generator().manual_seed(int(rng.integers(2**63)))
        obs, info = env.reset(seed=int(rng.integers(2**31)))
        stats = _episode(local, env, obs, info, args, shared, generator, episode)
        with _locked(shared):
            shared.finished.value += 1
            shared.env_steps.value += stats["length"]
            stats["episode"] = shared.finished.value
        shared.messages.put(("episode", rank, stats))


def _claim(args: Args, shared: Shared) -> tuple[int, bool] | None:
    """The next episode to run and whether the worker waited for a checkpoint before it;
    ``None`` when every episode is claimed."""
    waited = False
    while True:
        _exit_if_orphaned()
        with _locked(shared):
            episode = int(shared.started.value)
            if episode >= args.episodes:
                return None
            if not (_checkpoint_after(episode, args) and shared.saved.value < episode):
                shared.started.value += 1
                return episode, waited
        waited = True
        time.sleep(0.002)


@contextlib.contextmanager
def _locked(shared: Shared) -> Iterator[None]:
    """``shared.lock``, held; a worker whose coordinator died (killed, perhaps while holding
    the lock) exits instead of waiting for it forever."""
    while not shared.lock.acquire(timeout=1.0):
        _exit_if_orphaned()
    try:
        yield
    finally:
        shared.lock.release()


def _exit_if_orphaned() -> None:
    parent = multiprocessing.parent_process()
    if parent is not None and not parent.is_alive():
        os._exit(0)  # nobody is left to report to


def _checkpoint_after(episodes: int, args: Args) -> bool:
    """Whether a checkpoint is written once ``episodes`` training episodes are finished."""
    return (
        args.logdir is not None
        and 0 < episodes < args.episodes
        and (episodes % args.checkpoint_every == 0)
    )


def _episode(
    local: RAA3C,
    env: gym.Env[Any, Any],
    obs: Any,
    info: dict[str, Any],
    args: Args,
    shared: Shared,
    generator: torch.Generator,
    episode: int,
) -> dict[str, Any]:
    """Runs training episode ``episode`` with updates every ``args.buffer`` steps; its
    statistics. A NaN or infinity in an observation or a reward is a
    :class:`scaffolding.NonFiniteInputError` at the step where it enters."""
    images: list[torch.Tensor] = []
    masks: list[torch.Tensor] = []
    locations: list[torch.Tensor] = []
    actions: list[int] = []
    rewards: list[float] = []
    sums = {"policy": 0.0, "location": 0.0, "value": 0.0, "entropy": 0.0, "sigma": 0.0}
    updates, total, length, lr = 0, 0.0, 0, 0.0
    terminated = truncated = False
    check_finite(obs, f"the first observation of episode {episode}", 0)
    ahead: Forward | None = None  # the pass over ``obs`` made for a bootstrap, which then acts
    while not (terminated or truncated):
        image, mask = image_tensor(obs), mask_tensor(info)
        if ahead is None:
            with torch.no_grad():
                out = local(image, mask, generator)
        else:
            out, ahead = ahead, None
        action = sample_action(out.logits, generator)
        obs, reward, terminated, truncated, info = env.step(action)
        check_finite(obs, f"the observation of episode {episode}", length + 1)
        check_finite(float(reward), f"the reward of episode {episode}", length + 1)
        images.append(image)
        masks.append(mask)
        locations.append(out.locations)
        actions.append(action)
        rewards.append(float(reward))
        total += float(reward)
        length += 1
        if len(actions) < args.buffer and not (terminated or truncated):
            continue
        bootstrap = 0.0
        if not terminated:
            # The local model changes only between episodes: this pass is the next step's.
            with torch.no_grad():
                ahead = local(image_tensor(obs), mask_tensor(info), generator)
            bootstrap = float(ahead.value)
        replay = local(torch.cat(images), torch.cat(masks), generator, torch.cat(locations))
        losses = hybrid_loss(replay, torch.tensor(actions), torch.tensor(rewards), bootstrap, args)
        local.zero_grad(set_to_none=True)
        losses.total(args.entropy).backward()  # type: ignore[no-untyped-call, unused-ignore]
        with _locked(shared):
            lr = learning_rate(args, shared.finished.value)
            for group in shared.optimizer.param_groups:
                group["lr"] = lr
            for master, own in zip(shared.model.parameters(), local.parameters(), strict=True):
                master.grad = own.grad
            shared.optimizer.step()
        for name in ("policy", "location", "value", "entropy"):
            sums[name] += float(getattr(losses, name).detach())
        sums["sigma"] += float(replay.sigma.mean())
        updates += 1
        images, masks, locations, actions, rewards = [], [], [], [], []
    stats: dict[str, Any] = {k: v / max(updates, 1) for k, v in sums.items()}
    stats.update(reward=total, length=length, success=bool(terminated), learning_rate=lr)
    return stats


# ---------------------------------------------------------------------------------------------
# Checkpoints and the exported policy


def card(model: RAA3C, env: gym.Env[Any, Any]) -> dict[str, Any]:
    """The JSON card of an exported policy."""
    s = model.shape
    arguments = dict(env.unwrapped.world.arguments)  # type: ignore[attr-defined]
    return {
        "format": FORMAT,
        "version": VERSION,
        "architecture": "raa3c",
        "env": {"id": ENV_ID, "scenario": "tool-centered", "arguments": arguments},
        "frame": arguments["frame"],
        "observation": {"shape": [IMAGE, IMAGE, 1], "dtype": "float32", "range": [0.0, 1.0]},
        "n_actions": s.n_actions,
        "glimpses": s.glimpses,
        "glimpse_size": GLIMPSE,
        "coarse_factor": COARSE,
        "eta": s.eta,
        "context_size": s.context_size,
        "context_init": s.context_init,
        "random_locations": s.random_locations,
        "sigma_min": s.sigma_min,
        "first_glimpse": "uniform",
        "location_distribution": "normal truncated to [-1, 1]",
        "glimpse_units": list(GLIMPSE_UNITS),
        "lstm_units": list(LSTM_UNITS),
        "location_units": LOCATION_UNITS,
        "tensors": {k: list(v.shape) for k, v in model.state_dict().items()},
    }


def export_policy(model: RAA3C, directory: Path) -> None:
    """Writes ``directory/model.safetensors`` and ``directory/card.json``, each atomically."""
    from safetensors.torch import save

    directory.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().contiguous() for k, v in model.state_dict().items()}
    env = make_env()
    with atomic_write(directory / "model.safetensors") as f:
        f.write(save(tensors))
    with atomic_write(directory / "card.json", "w") as f:
        f.write(json.dumps(card(model, env), indent=1) + "\n")
    env.close()


def load_policy(directory: Path) -> RAA3C:
    """The network of an exported policy (``directory`` or ``directory/policy``); anything
    else is a :class:`scaffolding.agents.policies.PolicyError`."""
    if (directory / POLICY / "card.json").exists():
        directory = directory / POLICY
    meta, tensors = read_policy(directory, "raa3c")
    try:
        shape = Shape(
            int(meta["n_actions"]),
            int(meta["glimpses"]),
            float(meta["eta"]),
            int(meta["context_size"]),
            int(meta["context_init"]),
            bool(meta["random_locations"]),
            float(meta["sigma_min"]),
        )
        model = RAA3C(shape)
        model.load_state_dict(tensors)
    except (KeyError, TypeError, ValueError, AttributeError, RuntimeError) as e:
        raise PolicyError(f"{directory}: the weights do not match the card: {e}") from e
    return model


# ---------------------------------------------------------------------------------------------
# Training


def _writer(logdir: str | None) -> Any:
    """A TensorBoard writer, or ``None`` without a logdir or without tensorboard."""
    if logdir is None:
        return None
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(logdir)


@dataclass
class Progress:
    """What the coordinator accumulates (and a checkpoint holds)."""

    curve: list[dict[str, Any]] = field(default_factory=list)
    """⟨R⟩ of the evaluations"""
    windows: list[dict[str, Any]] = field(default_factory=list)
    """⟨R⟩ of each --window training episodes"""
    pending: list[float] = field(default_factory=list)
    """rewards of the training episodes since the last window"""


def train(args: Args) -> dict[str, Any]:
    """Trains one RAA3C with ``args.workers`` asynchronous workers and returns the result."""
    problem = check_args(args)
    if problem:
        raise ValueError(problem)
    torch.set_num_threads(1)
    started = time.monotonic()
    torch.manual_seed(args.seed)  # the initial weights

    env = make_env()
    n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
    env.close()
    model = RAA3C(Shape.of(args, n_actions))
    model.share_memory()
    optimizer = SharedAdam(model.parameters(), args.learning_rate)
    progress = Progress()
    done = 0
    logdir = Path(args.logdir) if args.logdir is not None else None
    if logdir is not None:
        logdir.mkdir(parents=True, exist_ok=True)
        checkpoint = logdir / CHECKPOINT
        if args.resume and checkpoint.exists():
            state = load_checkpoint(checkpoint, _CHECKPOINT_KEYS)
            try:
                done = restore(state, args, model, optimizer, progress)
            except ValueError as e:
                raise CheckpointError(f"{checkpoint}: {e}") from e
    # Fresh interpreters; torch's reductions share the tensors' memory with them.
    context = multiprocessing.get_context("spawn")
    shared = Shared(
        model,
        optimizer,
        context.Lock(),
        context.Value("q", done),
        context.Value("q", done),
        context.Value("q", 0),
        context.Value("q", done),
        context.Queue(),
    )
    writer = _writer(args.logdir)
    bar = _cli.progress(args.episodes, "raa3c", enabled=args.progress, initial=done)
    next_eval = done if not progress.curve else (done // args.eval_every + 1) * args.eval_every
    received = done
    workers = []
    with bar:
        if next_eval <= done < args.episodes:
            _evaluate(model, args, done, progress, writer)
            next_eval = done + args.eval_every
        # Training time: from the workers' start (their start-up included) to their end.
        training_started = time.monotonic()
        if done < args.episodes:
            workers = [
                context.Process(target=_worker, args=(rank, args, shared), daemon=True)
                for rank in range(args.workers)
            ]
            for w in workers:
                w.start()
        try:
            running = len(workers)
            while running:
                try:
                    kind, rank, payload = shared.messages.get(timeout=0.2)
                except queue.Empty:
                    _check_alive(workers)
                    continue
                if kind == "error":
                    own, trace = payload
                    if own is not None:
                        raise own
                    raise RuntimeError(f"worker {rank} failed:\n{trace}")
                if kind == "done":
                    running -= 1
                    continue
                _record_episode(payload, args, progress, writer)
                bar.update()
                received += 1
                episode = int(payload["episode"])
                if episode >= next_eval and episode < args.episodes:
                    _evaluate(_snapshot(shared), args, next_eval, progress, writer)
                    next_eval += args.eval_every
                if logdir is not None and _checkpoint_after(received, args):
                    # Every worker waits to claim the next episode (see _claim).
                    save_checkpoint(_state(args, shared, progress), logdir / CHECKPOINT)
                    shared.saved.value = received
        finally:
            for w in workers:
                if w.is_alive():
                    w.terminate()
                w.join()
    training_seconds = time.monotonic() - training_started
    episodes = int(shared.finished.value)
    if not progress.curve or progress.curve[-1]["episode"] != episodes:
        _evaluate(model, args, episodes, progress, writer)
    if logdir is not None:
        save_checkpoint(_state(args, shared, progress), logdir / CHECKPOINT)
        export_policy(model, logdir / POLICY)
    if writer is not None:
        writer.close()
    steps = int(shared.env_steps.value)
    best = max(progress.curve, key=lambda p: p["mean_reward"])
    result = {
        "glimpses": args.glimpses,
        "episodes": episodes,
        "seed": args.seed,
        "workers": args.workers,
        "random_locations": args.random_locations,
        "context_size": args.context_size,
        "context_init": args.context_init,
        "best_mean_reward": best["mean_reward"],
        "best_episode": best["episode"],
        "final_mean_reward": progress.curve[-1]["mean_reward"],
        "curve": progress.curve,
        "train_curve": progress.windows,
        "parameters": sum(p.numel() for p in model.parameters()),
        "env_steps": steps,
        "training_seconds": training_seconds,
        "env_steps_per_second": steps / training_seconds if steps else 0.0,
        "episodes_per_hour": (episodes - done) * 3600 / training_seconds if steps else 0.0,
        "wall_seconds": time.monotonic() - started,
    }
    if logdir is not None:
        with atomic_write(logdir / RESULT, "w") as f:
            f.write(json.dumps(result, indent=1) + "\n")
    return result


def _check_alive(workers: Sequence[Any]) -> None:
    """Raises if a worker died without reporting (killed, out of memory)."""
    for rank, w in enumerate(workers):
        if w.exitcode not in (None, 0):
            raise RuntimeError(f"worker {rank} exited with status {w.exitcode}")


def _snapshot(shared: Shared) -> RAA3C:
    """A private copy of the master model, taken while no worker writes it."""
    copy = RAA3C(shared.model.shape)
    with shared.lock:
        copy.load_state_dict(shared.model.state_dict())
    return copy


def _state(args: Args, shared: Shared, progress: Progress) -> dict[str, Any]:
    """The checkpoint: arguments, counters, curves, the master model and the shared Adam
    state (with its step counts), read under the lock. No random stream is in it: the
    coordinator's evaluations seed their own, the workers' derive from (seed, episodes)."""
    with shared.lock:
        state = {
            "args": dataclasses.asdict(args),
            "episodes": int(shared.finished.value),
            "curve": list(progress.curve),
            "windows": list(progress.windows),
            "pending": list(progress.pending),
            "model": {k: v.clone() for k, v in shared.model.state_dict().items()},
            "optimizer": _clone(shared.optimizer.state_dict()),
        }
    return state


def _clone(value: Any) -> Any:
    """A deep copy of a state dict's tensors (so that saving does not race the workers)."""
    if isinstance(value, torch.Tensor):
        return value.clone()
    if isinstance(value, dict):
        return {k: _clone(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clone(v) for v in value]
    return value


def restore(
    state: dict[str, Any], args: Args, model: RAA3C, optimizer: SharedAdam, progress: Progress
) -> int:
    """Loads a checkpoint of a run with the same arguments into the shared model and
    optimiser (in place) and ``progress``; returns the episodes it had finished. A checkpoint
    of other arguments is a ``ValueError``."""
    saved = state["args"]
    changed = [
        k for k, v in dataclasses.asdict(args).items() if k not in _RESUMABLE and saved.get(k) != v
    ]
    if changed:
        raise ValueError(f"the checkpoint was made with other arguments: {changed}")
    model.load_state_dict(state["model"])
    optimizer.restore(state["optimizer"])
    progress.curve = list(state["curve"])
    progress.windows = list(state["windows"])
    progress.pending = list(state["pending"])
    return int(state["episodes"])


def _evaluate(model: RAA3C, args: Args, episode: int, progress: Progress, writer: Any) -> None:
    returns, successes, lengths = evaluate(model, args.eval_episodes, (args.seed, 2))
    n = len(returns)
    mean = sum(returns) / n
    sem = math.sqrt(sum((r - mean) ** 2 for r in returns) / (n - 1) / n) if n > 1 else 0.0
    point = {
        "episode": episode,
        "mean_reward": mean,
        "sem": sem,
        "success_rate": sum(successes) / n,
        "mean_length": sum(lengths) / n,
    }
    progress.curve.append(point)
    if writer is not None:
        for key in ("mean_reward", "success_rate", "mean_length"):
            writer.add_scalar(f"eval/{key}", point[key], episode)


def _record_episode(stats: dict[str, Any], args: Args, progress: Progress, writer: Any) -> None:
    episode = int(stats["episode"])
    progress.pending.append(float(stats["reward"]))
    if len(progress.pending) >= args.window:
        mean = sum(progress.pending) / len(progress.pending)
        progress.windows.append({"episode": episode, "mean_reward": mean})
        progress.pending = []
        if writer is not None:
            writer.add_scalar("train/mean_reward", mean, episode)
    if writer is not None:
        for key in ("policy", "location", "value"):
            writer.add_scalar(f"loss/{key}", stats[key], episode)
        for key in ("entropy", "sigma", "learning_rate", "length", "reward"):
            writer.add_scalar(f"train/{key}", stats[key], episode)


# ---------------------------------------------------------------------------------------------
# Playing a policy: the picture of Fig. 11.2


@dataclass
class Frame:
    """What one glimpse shows."""

    world: npt.NDArray[np.uint8]
    """the 300 × 300 × 3 view"""
    image: npt.NDArray[np.float32]
    """the 84 × 84 agent image"""
    centres: list[tuple[float, float]]
    """the glimpse centres so far in this step, (col, row) pixels"""
    patches: npt.NDArray[np.float32]
    """the current glimpse: fine and coarse 10 × 10 patches (2, 10, 10)"""
    caption: str


def play_frames(model: RAA3C, episodes: int, seed: int) -> Iterator[Frame]:
    """One frame per glimpse of ``episodes`` episodes of the policy (drawn actions)."""
    generator = torch.Generator().manual_seed(seed)
    env = make_env(render=True)
    try:
        obs, info = env.reset(seed=seed)
        for episode in range(episodes):
            total, step, terminated, truncated = 0.0, 0, False, False
            while not (terminated or truncated):
                world = np.asarray(env.render(), dtype=np.uint8)
                image = image_tensor(obs)
                with torch.no_grad():
                    out = model(image, mask_tensor(info), generator)
                action = sample_action(out.logits, generator)
                locations = out.locations[0]
                centres = glimpse_centres(locations, model.shape.eta)
                for s in range(len(locations)):
                    patches = glimpse(image, locations[s : s + 1], model.shape.eta)
                    yield Frame(
                        world,
                        image[0].numpy(),
                        [(float(c), float(r)) for c, r in centres[: s + 1]],
                        patches.reshape(2, GLIMPSE, GLIMPSE).numpy(),
                        f"episode {episode + 1}, step {step + 1}, glimpse {s + 1}/"
                        f"{len(locations)}, action {action}, return {total:.1f}",
                    )
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                step += 1
            obs, info = env.reset()
    finally:
        env.close()


def draw_frame(frame: Frame) -> npt.NDArray[np.uint8]:
    """The world, the agent image with the eye's path and the current glimpse boxes, and the
    current glimpse (fine above coarse), side by side with a caption: ``(320, 760, 3)``."""
    from PIL import Image, ImageDraw

    side, scale = 300, 300 / IMAGE
    canvas = Image.new("RGB", (760, 320), "white")
    canvas.paste(Image.fromarray(frame.world), (0, 0))
    gray = Image.fromarray((frame.image * 255).astype(np.uint8)).convert("RGB")
    canvas.paste(gray.resize((side, side), Image.Resampling.NEAREST), (310, 0))
    pen = ImageDraw.Draw(canvas)
    path = [(310 + c * scale, r * scale) for c, r in frame.centres]
    if len(path) > 1:
        pen.line(path, fill=(0, 200, 0), width=2)
    for x, y in path:
        pen.ellipse((x - 3, y - 3, x + 3, y + 3), fill=(0, 200, 0))
    x, y = path[-1]
    for size, colour in ((GLIMPSE, (255, 60, 60)), (GLIMPSE * COARSE, (255, 200, 0))):
        half = size / 2 * scale
        pen.rectangle((x - half, y - half, x + half, y + half), outline=colour, width=2)
    for i, patch in enumerate(frame.patches):
        tile = Image.fromarray((patch * 255).astype(np.uint8)).convert("RGB")
        canvas.paste(tile.resize((140, 140), Image.Resampling.NEAREST), (615, 5 + 150 * i))
    pen.text((5, 303), frame.caption, fill=(0, 0, 0))
    return np.asarray(canvas)


#: The video formats of ``--video``: MP4 by imageio-ffmpeg, GIF by Pillow.
VIDEO_SUFFIXES = (".mp4", ".gif")


def write_video(pictures: Sequence[npt.NDArray[np.uint8]], video: Path, glimpses: int) -> None:
    """Writes the pictures as a video at 4 frames a second (MP4 by imageio-ffmpeg or GIF by
    Pillow, after ``video``'s suffix) and then the first step's ``glimpses`` pictures side by
    side as a PNG strip beside it (``video`` with the suffix ``.png``), each file atomically."""
    import imageio.v2 as imageio
    from PIL import Image

    if video.suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"{video}: the video must be one of {', '.join(VIDEO_SUFFIXES)}")
    # The encoders write to a named file: a temporary one beside, renamed when complete.
    tmp = video.with_name(f".{video.stem}.tmp{video.suffix}")
    # 4 frames a second: ffmpeg takes a rate, Pillow a duration per frame (ms).
    timing: dict[str, Any] = (
        {"fps": 4, "macro_block_size": 8}
        if video.suffix == ".mp4"
        else {"duration": 250, "loop": 0}
    )
    try:
        with imageio.get_writer(tmp, **timing) as out:  # type: ignore[arg-type, unused-ignore]
            for picture in pictures:
                out.append_data(picture)  # type: ignore[attr-defined, unused-ignore]
        os.replace(tmp, video)
    finally:
        tmp.unlink(missing_ok=True)
    strip = np.concatenate(list(pictures[:glimpses]), axis=1)
    with atomic_write(video.with_suffix(".png")) as f:
        Image.fromarray(strip).save(f, format="PNG")


def play(args: Args) -> dict[str, Any]:
    """``--play``: runs the policy in ``args.play``; with ``--video`` writes its pictures."""
    assert args.play is not None
    model = load_policy(Path(args.play))
    frames = list(play_frames(model, args.play_episodes, args.seed))
    result: dict[str, Any] = {"frames": len(frames), "glimpses": model.shape.glimpses}
    if args.video is not None:
        video = Path(args.video)
        write_video([draw_frame(f) for f in frames], video, model.shape.glimpses)
        result.update(video=str(video), strip=str(video.with_suffix(".png")))
    return result


def main(argv: Sequence[str] | None = None) -> None:
    """The CLI: trains (or plays), prints the result as one JSON line."""
    args = parse_args(argv)
    if args.play is None:
        print(json.dumps(train(args)))
        return
    try:
        result = play(args)
    except ValueError as e:  # not a policy directory
        raise _cli.UsageError(str(e)) from e
    print(json.dumps(result))


if __name__ == "__main__":
    _cli.run(main)
