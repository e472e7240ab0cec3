"""The haptic attention model (HAM, §6.2 and §12.2 of the thesis), one file in cleanrl's manner.

A recurrent classifier that identifies an object from a few haptic glances and learns where to
place them. Per glance the *tactile network* merges the pressure image (16 × 16, flattened and
divided by its maximum) with the pose; the *memory* (an LSTM of 256 units, or with
``--core mlp`` the original RAM's rectified recurrence) accumulates the features; the
*location network* (four 64-unit heads: μ by tanh, σ by sigmoid) draws the next pose from a
Gaussian, redrawing coordinates outside [-1, 1]; a softmax *classifier* names the object and a
linear *baseline* predicts the reward. The first glance is at a uniformly random pose.

Locations ``(u, v)`` ∈ [-1, 1]² are the network's; the sensor goes to ``(x, phi) =
(u, 0.3π·v)``. Training follows eq. 6.1/6.2: reward 1 for a correct final classification,
cross-entropy on the final classification plus β·REINFORCE on every drawn location with the
per-glance baseline ``b(τ_1:s)`` (the gradient into the location and baseline layers stops at
the memory, as in §5.1), baseline by squared error on every prefix. The gradients of the 64
objects of a batch are summed (the thesis accumulates them per object). SGD with Nesterov
momentum 0.9; α = max(α_min, α0·δ^⌊t/T⌋) with Tab. B.12's α0 = 8·10⁻⁴, δ = 0.97, T = 800,
α_min = 10⁻⁶; β = 0.4; He-normal weights, zero biases. Two additions keep the summed
gradients finite (without them 3-glance runs overflow within a few hundred steps): the
gradient's global norm is clipped to 10 and σ is at least 0.05. ``--random-locations`` is the
ablation π_rloc of Tab. C.1 (every glance uniformly random; the location network is unused).

    python -m scaffolding.agents.ham --dataset grid.mcap --glances 3 --steps 10000 \\
        --seed 1 --logdir runs/ham-3 --live-eval
    python -m scaffolding.agents.ham --dataset synthetic --steps 200 --logdir /tmp/ham

``--dataset`` is an MCAP glance file, an ``.npz`` of its arrays, or ``synthetic`` (the toy
profiles of :class:`scaffolding.agents.glances.SyntheticSource` on a 41 × 41 grid). The run
writes TensorBoard scalars (``loss/*``, ``train/*``, ``eval/accuracy_glance_<s>``) when
``tensorboard`` is installed, a checkpoint ``DIR/checkpoint.pt`` (written atomically, with
the optimiser's and every random stream's state: ``--resume`` continues bit for bit, also
after a SIGKILL; a damaged checkpoint is a :class:`scaffolding.CheckpointError`, exit status 2),
and prints one JSON object, also saved as ``DIR/result.json``. A NaN or infinite glance image
is a :class:`scaffolding.NonFiniteInputError` at the step it enters.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as F
from torch import nn

from scaffolding import _cli
from scaffolding._common import atomic_write
from scaffolding._native import CheckpointError, InvalidConfigError
from scaffolding.agents import rundir
from scaffolding.agents.checkpoints import load_checkpoint, save_checkpoint
from scaffolding.agents.devices import Device, resolve
from scaffolding.agents.finite import check_finite
from scaffolding.agents.glances import (
    PHI_MAX,
    TAXELS,
    GlanceSource,
    LiveSource,
    RecordedSource,
    SyntheticSource,
)

CHECKPOINT = "checkpoint.pt"
RESULT = "result.json"


@dataclass
class Args:
    """The arguments of one HAM run (defaults: Tab. B.12 and §12.3)."""

    dataset: str = "synthetic"
    """glance data: an MCAP file, an .npz of its arrays, or synthetic"""
    glances: int = 3
    """haptic glances per classification (the first at a random pose)"""
    steps: int = 10_000
    """training steps (one batch each)"""
    seed: int = 1
    """seed of every random stream (weights, objects, poses)"""
    logdir: str | None = None
    """directory for TensorBoard scalars, the checkpoint and result.json"""
    batch_size: int = 64
    """objects per training batch, drawn uniformly"""
    learning_rate: float = 8e-4
    """initial learning rate α0"""
    lr_decay: float = 0.97
    """learning rate decay factor δ, applied every lr_decay_steps steps"""
    lr_decay_steps: int = 800
    """steps T between two decays of the learning rate"""
    lr_min: float = 1e-6
    """lower bound α_min of the learning rate"""
    momentum: float = 0.9
    """Nesterov momentum of SGD"""
    beta: float = 0.4
    """weight β of the REINFORCE term of eq. 6.1"""
    hidden: int = 64
    """units of the tactile and location networks' layers"""
    memory: int = 256
    """units of the memory (LSTM hidden state)"""
    core: Literal["lstm", "mlp"] = "lstm"
    """memory network: lstm, or mlp (rectified recurrence without gates)"""
    random_locations: bool = False
    """draw every glance uniformly at random (the π_rloc ablation)"""
    sigma_min: float = 0.05
    """floor of the location policy's standard deviation: ζ_μ grows as 1/σ², and without a
    floor a collapsing σ drives the location heads to overflow"""
    max_grad_norm: float = 10.0
    """clip the gradient's global norm to this (0: no clipping)"""
    eval_every: int = 500
    """steps between accuracy evaluations during training (0: only at the end)"""
    eval_batches: int = 100
    """fresh batches per accuracy evaluation"""
    live_eval: bool = False
    """also evaluate the final model on the live simulator (accuracy_live)"""
    live_batches: int = 20
    """batches of the live evaluation"""
    checkpoint_every: int = 1000
    """steps between checkpoints (one is always written at the end)"""
    resume: bool = False
    """continue from logdir's checkpoint if there is one"""
    force: bool = False
    """start afresh in a logdir that holds an earlier run's checkpoint and result"""
    threads: int = 0
    """torch intra-op threads (0: leave torch's default)"""
    device: Device = "auto"
    """where the network runs: auto (the GPU if torch sees one), cpu or cuda"""
    progress: bool = True
    """show a progress bar on standard error"""


#: What a checkpoint holds (:meth:`Run.state`).
_CHECKPOINT_KEYS = (
    "args",
    "step",
    "curve",
    "model",
    "optimizer",
    "numpy",
    "generator",
    "torch",
    "python",
)

#: Fields that may differ between a checkpointed run and its resumption.
_RESUMABLE = {
    "steps",
    "resume",
    "force",
    "live_eval",
    "live_batches",
    "threads",
    "device",
    "progress",
    "logdir",
}


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Command-line flags from :class:`Args` (``--batch-size 32``, ``--random-locations``),
    parsed by tyro; ``--help`` shows each field's docstring and default. A bad value or
    combination raises :class:`scaffolding._cli.UsageError`, and so does a ``--logdir`` that
    cannot take the run (see :func:`scaffolding._cli.check_logdir`)."""
    args = _cli.parse(Args, argv, module="scaffolding.agents.ham", doc=__doc__, check=check_args)
    rundir.check_logdir(args, (CHECKPOINT, RESULT))
    return args


def check_args(args: Args) -> str | None:
    """What is wrong with ``args``, or ``None``."""
    counts = ("glances", "steps", "batch_size", "lr_decay_steps", "hidden", "memory")
    for name in (*counts, "eval_batches", "live_batches", "checkpoint_every"):
        if getattr(args, name) < 1:
            return f"--{name.replace('_', '-')} must be at least 1"
    if args.eval_every < 0 or args.threads < 0:
        return "--eval-every and --threads must not be negative"
    if args.core not in ("lstm", "mlp"):
        return f"--core must be lstm or mlp, got {args.core!r}"
    reals = (
        "learning_rate",
        "lr_decay",
        "lr_min",
        "momentum",
        "beta",
        "sigma_min",
        "max_grad_norm",
    )
    if not all(math.isfinite(getattr(args, n)) and getattr(args, n) >= 0 for n in reals):
        return f"{', '.join('--' + n.replace('_', '-') for n in reals)} must be finite and ≥ 0"
    if not 0 < args.sigma_min < 1:
        return "--sigma-min must be in (0, 1)"
    return rundir.check_resume(args)


# ---------------------------------------------------------------------------------------------
# The networks


class TactileNetwork(nn.Module):
    """Pressure (256) and pose (2), each through a rectified layer of ``hidden`` units, then
    concatenated and through two more (the glimpse network of §5.1 with 64-unit layers)."""

    def __init__(self, hidden: int) -> None:
        super().__init__()
        self.pressure = nn.Linear(TAXELS * TAXELS, hidden)
        self.pose = nn.Linear(2, hidden)
        self.merge = nn.Sequential(
            nn.Linear(2 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()
        )

    def forward(self, pressure: torch.Tensor, location: torch.Tensor) -> torch.Tensor:
        """Features ``(B, hidden)`` of ``pressure`` ``(B, 256)`` at ``location`` ``(B, 2)``."""
        p = F.relu(self.pressure(pressure))
        pose = F.relu(self.pose(location))
        out: torch.Tensor = self.merge(torch.cat([p, pose], dim=1))
        return out


State = tuple[torch.Tensor, torch.Tensor]


class Memory(nn.Module):
    """The memory network: an LSTM cell, or (``mlp``) h' = ReLU(W_g g + W_h h)."""

    def __init__(self, core: str, inputs: int, units: int) -> None:
        super().__init__()
        self.core = core
        self.units = units
        if core == "lstm":
            self.cell: nn.Module = nn.LSTMCell(inputs, units)
        else:
            self.cell = nn.Linear(inputs + units, units)

    def initial(self, batch: int) -> State:
        """The zero state of a batch."""
        zeros = torch.zeros(batch, self.units, device=next(self.parameters()).device)
        return zeros, zeros

    def forward(self, features: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        """The output ``(B, units)`` and next state after ``features``."""
        if self.core == "lstm":
            h, c = self.cell(features, state)
            return h, (h, c)
        h = F.relu(self.cell(torch.cat([features, state[0]], dim=1)))
        return h, (h, state[1])


class LocationNetwork(nn.Module):
    """Four heads (μ_x, μ_φ by tanh, σ_x, σ_φ by sigmoid), each a rectified layer of
    ``hidden`` units and one output."""

    def __init__(self, inputs: int, hidden: int, sigma_min: float) -> None:
        super().__init__()
        self.heads = nn.ModuleList(
            nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, 1))
            for _ in range(4)
        )
        self.sigma_min = sigma_min

    def forward(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and standard deviation ``(B, 2)`` each of the next location."""
        mu_x, mu_phi, s_x, s_phi = (head(h) for head in self.heads)
        mu = torch.tanh(torch.cat([mu_x, mu_phi], dim=1))
        sigma = torch.sigmoid(torch.cat([s_x, s_phi], dim=1)).clamp(min=self.sigma_min)
        return mu, sigma


class HAM(nn.Module):
    """Tactile network, memory, location network, classifier and baseline."""

    def __init__(self, n_objects: int, args: Args) -> None:
        super().__init__()
        self.tactile = TactileNetwork(args.hidden)
        self.memory = Memory(args.core, args.hidden, args.memory)
        self.location = LocationNetwork(args.memory, args.hidden, args.sigma_min)
        self.classifier = nn.Linear(args.memory, n_objects)
        self.baseline = nn.Linear(args.memory, 1)
        for name, p in self.named_parameters():
            if "bias" in name:
                nn.init.zeros_(p)
            else:
                nn.init.kaiming_normal_(p, nonlinearity="relu")


def pressure_input(images: npt.NDArray[np.float32]) -> torch.Tensor:
    """``(B, 16, 16)`` images → ``(B, 256)``, each divided by its maximum (blank stays 0)."""
    p = torch.from_numpy(np.ascontiguousarray(images, dtype=np.float32)).reshape(len(images), -1)
    peak = p.amax(dim=1, keepdim=True)
    return torch.where(peak > 0, p / peak.clamp(min=1e-12), torch.zeros_like(p))


def sensor_pose(location: torch.Tensor) -> npt.NDArray[np.float64]:
    """Locations ``(u, v)`` ∈ [-1, 1]² → sensor poses ``(x, phi) = (u, 0.3π·v)``."""
    pose: npt.NDArray[np.float64] = location.detach().to(torch.float64).numpy().copy()
    pose[:, 1] *= PHI_MAX
    return pose


def uniform_location(batch: int, generator: torch.Generator) -> torch.Tensor:
    """Uniform locations in [-1, 1]²."""
    return torch.rand(batch, 2, generator=generator) * 2.0 - 1.0


def sample_in_range(
    mu: torch.Tensor, sigma: torch.Tensor, generator: torch.Generator, tries: int = 100
) -> torch.Tensor:
    """Draws from N(μ, σ) and redraws every coordinate outside [-1, 1] (§6.2), at most
    ``tries`` times; what is still outside is then clipped."""
    z = mu + sigma * torch.randn(mu.shape, generator=generator)
    for _ in range(tries):
        outside = z.abs() > 1.0
        if not bool(outside.any()):
            break
        z = torch.where(outside, mu + sigma * torch.randn(mu.shape, generator=generator), z)
    return z.clamp(-1.0, 1.0)


def gaussian_log_prob(x: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """log N(x; μ, σ); its gradients are the eligibilities ζ_μ (eq. 2.17) and ζ_σ (eq. 2.18)."""
    return -((x - mu) ** 2) / (2 * sigma**2) - torch.log(sigma) - 0.5 * math.log(2 * math.pi)


@dataclass
class Rollout:
    """One batch of glance sequences."""

    logits: list[torch.Tensor]
    """classifier logits (B, objects) after each glance"""
    baselines: list[torch.Tensor]
    """baseline (B,) after each glance"""
    log_probs: list[torch.Tensor]
    """log N(l; μ, σ) (B,) of each drawn location (glances 2..S)"""
    locations: list[torch.Tensor] = field(default_factory=list)
    """the location (B, 2) of each glance"""


def rollout(
    model: HAM,
    source: GlanceSource,
    labels: npt.NDArray[np.int64],
    glances: int,
    generator: torch.Generator,
    random_locations: bool,
    step: int = 0,
) -> Rollout:
    """Runs ``glances`` glances onto the objects ``labels``: the first at a random pose, the
    others where the location network (or, ``random_locations``, chance) sends them. A glance
    image with a NaN or infinity raises :class:`scaffolding.NonFiniteInputError` naming the
    training ``step``. The locations are drawn on the CPU, whatever the model's device, so
    that a run's random stream does not depend on it."""
    batch = len(labels)
    device = model.classifier.weight.device
    location = uniform_location(batch, generator)
    state = model.memory.initial(batch)
    out = Rollout([], [], [], [])
    for s in range(glances):
        out.locations.append(location)
        images = source.glance(labels, sensor_pose(location))
        check_finite(images, f"the pressure images of glance {s + 1}", step)
        features = model.tactile(pressure_input(images).to(device), location.to(device))
        h, state = model.memory(features, state)
        out.logits.append(model.classifier(h))
        out.baselines.append(model.baseline(h.detach()).squeeze(1))
        if s + 1 == glances:
            break
        if random_locations:
            location = uniform_location(batch, generator)
            continue
        mu, sigma = model.location(h.detach())
        location = sample_in_range(mu.detach().cpu(), sigma.detach().cpu(), generator)
        out.log_probs.append(gaussian_log_prob(location.to(device), mu, sigma).sum(1))
    return out


@dataclass
class Losses:
    """The parts of the hybrid loss of one batch (summed over its objects)."""

    classification: torch.Tensor
    reinforce: torch.Tensor
    baseline: torch.Tensor
    reward: torch.Tensor
    """mean reward (accuracy of the final classification)"""

    def total(self) -> torch.Tensor:
        """What the optimiser minimises."""
        return self.classification + self.reinforce + self.baseline


def hybrid_loss(out: Rollout, labels: torch.Tensor, beta: float) -> Losses:
    """Eq. 6.1 (cross-entropy + β·REINFORCE with baseline) and eq. 6.2 (baseline error on
    every prefix τ_1:s); the location drawn after glance s uses the baseline b(τ_1:s)."""
    final = out.logits[-1]
    reward = (final.argmax(1) == labels).to(final.dtype)
    classification = F.cross_entropy(final, labels, reduction="sum")
    reinforce = final.new_zeros(())
    # The location drawn after glance s pairs with b(τ_1:s); the last baseline has none.
    for log_prob, b in zip(out.log_probs, out.baselines, strict=False):
        reinforce = reinforce - beta * ((reward - b.detach()) * log_prob).sum()
    baseline = sum(((reward - b) ** 2).sum() for b in out.baselines)
    assert isinstance(baseline, torch.Tensor)
    return Losses(classification, reinforce, baseline, reward.mean())


def learning_rate(args: Args, step: int) -> float:
    """α at training step ``step`` (0-based): max(α_min, α0·δ^⌊step/T⌋)."""
    return max(args.lr_min, args.learning_rate * args.lr_decay ** (step // args.lr_decay_steps))


def make_optimizer(model: HAM, args: Args) -> torch.optim.SGD:
    """SGD with Nesterov momentum."""
    return torch.optim.SGD(
        model.parameters(), lr=args.learning_rate, momentum=args.momentum, nesterov=True
    )


def evaluate(
    model: HAM,
    source: GlanceSource,
    args: Args,
    batches: int,
    seed: Sequence[int],
) -> list[float]:
    """Accuracy after each glance on ``batches`` fresh batches. Its random streams derive from
    ``seed`` alone, so evaluating never shifts the training streams."""
    rng = np.random.default_rng(list(seed))
    generator = torch.Generator().manual_seed(int(rng.integers(2**63)))
    correct = np.zeros(args.glances)
    with torch.no_grad():
        for _ in range(batches):
            labels = rng.integers(len(source.objects), size=args.batch_size)
            out = rollout(model, source, labels, args.glances, generator, args.random_locations)
            y = torch.from_numpy(labels).to(model.classifier.weight.device)
            for s, logits in enumerate(out.logits):
                correct[s] += float((logits.argmax(1) == y).sum())
    return [float(c) / (batches * args.batch_size) for c in correct]


# ---------------------------------------------------------------------------------------------
# Checkpoints


@dataclass
class Run:
    """Everything that evolves during training, as a checkpoint holds it."""

    model: HAM
    optimizer: torch.optim.SGD
    rng: np.random.Generator
    """draws the objects of each batch"""
    generator: torch.Generator
    """draws the poses"""
    step: int = 0
    curve: list[dict[str, Any]] = field(default_factory=list)

    def state(self, args: Args) -> dict[str, Any]:
        """The checkpoint contents."""
        return {
            "args": dataclasses.asdict(args),
            "step": self.step,
            "curve": self.curve,
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "numpy": self.rng.bit_generator.state,
            "generator": self.generator.get_state(),
            "torch": torch.get_rng_state(),
            "python": random.getstate(),
        }

    def restore(self, path: Path, args: Args) -> None:
        """Continues from the checkpoint ``path`` of a run with the same arguments; raises
        :class:`CheckpointError` for one that is unreadable, damaged or of other arguments."""
        state = load_checkpoint(path, keys=_CHECKPOINT_KEYS)
        saved = state["args"]
        changed = [
            k
            for k, v in dataclasses.asdict(args).items()
            if k not in _RESUMABLE and saved.get(k) != v
        ]
        if changed:
            raise CheckpointError(f"{path}: made with other arguments: {changed}")
        try:
            self.model.load_state_dict(state["model"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.rng.bit_generator.state = state["numpy"]
            self.generator.set_state(state["generator"])
            torch.set_rng_state(state["torch"])
            random.setstate(state["python"])
            self.step = int(state["step"])
            self.curve = list(state["curve"])
        except (KeyError, TypeError, ValueError, RuntimeError) as err:
            raise CheckpointError(f"{path}: a damaged checkpoint ({err})") from err


# ---------------------------------------------------------------------------------------------
# Glance sources and the training loop


def open_sources(args: Args) -> tuple[GlanceSource, Callable[[], GlanceSource]]:
    """The training source, and a function that opens the live one for ``--live-eval``."""
    if args.dataset == "synthetic":
        toy = SyntheticSource(noise=0.02, seed=args.seed)
        return toy.grid_dataset(), lambda: toy
    path = Path(args.dataset)
    data = (
        RecordedSource.from_npz(path) if path.suffix == ".npz" else RecordedSource.from_mcap(path)
    )

    def live() -> GlanceSource:
        from scaffolding import tactile  # type: ignore[attr-defined, unused-ignore]

        return LiveSource(tactile.Simulator(model=data.model, seed=args.seed), objects=data.objects)

    return data, live


def dataset_setup(source: GlanceSource) -> str:
    """What a run trained on, as the thesis' table setups name their datasets: ``arm sensor,
    6724 glances`` for a recording (its sensor and size), else the source's class."""
    if isinstance(source, RecordedSource):
        return f"{source.sensor} sensor, {len(source)} glances"
    return type(source).__name__


def train(
    args: Args,
    source: GlanceSource | None = None,
    live: Callable[[], GlanceSource] | None = None,
) -> dict[str, Any]:
    """Trains one HAM and returns the result (what the CLI prints). ``source`` and ``live``
    replace the glance sources that ``args.dataset`` would open."""
    problem = check_args(args)
    if problem:
        raise InvalidConfigError(problem)
    if source is None:
        source, opened_live = open_sources(args)
        live = live or opened_live
    if args.threads:
        torch.set_num_threads(args.threads)
    started = time.monotonic()

    # Seeding: every random stream of the run, in one place.
    random.seed(args.seed)
    np.random.seed(args.seed % 2**32)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    generator = torch.Generator().manual_seed(args.seed)

    device = resolve(args.device)
    model = HAM(len(source.objects), args).to(device)
    run = Run(model, make_optimizer(model, args), rng, generator)
    logdir = Path(args.logdir) if args.logdir is not None else None
    if logdir is not None:
        logdir.mkdir(parents=True, exist_ok=True)
        if args.resume and (logdir / CHECKPOINT).exists():
            run.restore(logdir / CHECKPOINT, args)
    writer = rundir.tensorboard(args.logdir)
    progress = _cli.progress(args.steps, "ham", enabled=args.progress, initial=run.step)
    try:
        while run.step < args.steps:
            lr = learning_rate(args, run.step)
            for group in run.optimizer.param_groups:
                group["lr"] = lr
            labels = rng.integers(len(source.objects), size=args.batch_size)
            out = rollout(
                model, source, labels, args.glances, generator, args.random_locations, run.step
            )
            losses = hybrid_loss(out, torch.from_numpy(labels).to(device), args.beta)
            total = losses.total()
            if not bool(torch.isfinite(total)):
                raise FloatingPointError(f"the loss is not finite at step {run.step}: {losses}")
            run.optimizer.zero_grad(set_to_none=True)
            total.backward()  # type: ignore[no-untyped-call, unused-ignore]
            if args.max_grad_norm:
                nn.utils.clip_grad_norm_(model.parameters(), args.max_grad_norm)
            run.optimizer.step()
            run.step += 1
            reward = float(losses.reward)
            progress.set_postfix(acc=f"{reward:.3f}", refresh=False)
            progress.update()
            if writer is not None:
                for name in ("classification", "reinforce", "baseline"):
                    writer.add_scalar(
                        f"loss/{name}", float(getattr(losses, name).detach()), run.step
                    )
                writer.add_scalar("train/reward", reward, run.step)
                writer.add_scalar("train/learning_rate", lr, run.step)
            if args.eval_every and run.step % args.eval_every == 0 and run.step < args.steps:
                _record(
                    run,
                    writer,
                    evaluate(model, source, args, args.eval_batches, (args.seed, run.step)),
                )
            if logdir is not None and run.step % args.checkpoint_every == 0:
                save_checkpoint(run.state(args), logdir / CHECKPOINT)
    finally:
        progress.close()
    final = evaluate(model, source, args, args.eval_batches, (args.seed, args.steps))
    if not run.curve or run.curve[-1]["step"] != run.step:
        _record(run, writer, final)
    if logdir is not None:
        save_checkpoint(run.state(args), logdir / CHECKPOINT)
    accuracy_live: float | None = None
    if args.live_eval:
        if live is None:
            raise InvalidConfigError("--live-eval needs a live glance source")
        live_accuracy = evaluate(model, live(), args, args.live_batches, (args.seed, args.steps, 1))
        accuracy_live = live_accuracy[-1]
        if writer is not None:
            writer.add_scalar("eval/accuracy_live", accuracy_live, run.step)
    if writer is not None:
        writer.close()
    result = {
        "glances": args.glances,
        "steps": run.step,
        "seed": args.seed,
        "dataset": args.dataset,
        "dataset_setup": dataset_setup(source),
        "core": args.core,
        "random_locations": args.random_locations,
        "accuracy": final[-1],
        "accuracy_per_glance": final,
        "accuracy_live": accuracy_live,
        "curve": run.curve,
        "parameters": sum(p.numel() for p in model.parameters()),
        "device": str(device),
        "wall_seconds": time.monotonic() - started,
    }
    if logdir is not None:
        with atomic_write(logdir / RESULT, "w") as f:
            f.write(json.dumps(result, indent=1) + "\n")
    return result


def _record(run: Run, writer: Any, accuracy: list[float]) -> None:
    run.curve.append({"step": run.step, "accuracy": accuracy[-1]})
    if writer is not None:
        for s, a in enumerate(accuracy, start=1):
            writer.add_scalar(f"eval/accuracy_glance_{s}", a, run.step)


def main(argv: Sequence[str] | None = None) -> None:
    """The CLI: trains, prints the result as one JSON line (errors: see :mod:`scaffolding._cli`,
    e.g. an unusable checkpoint or a non-finite glance is one line and exit status 2)."""
    print(json.dumps(train(parse_args(argv))))


if __name__ == "__main__":
    _cli.run(main)
