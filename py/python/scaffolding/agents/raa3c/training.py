"""The RAA3C's training: the arguments, the workers in lockstep (one process, one snapshot,
batched passes) or asynchronous (spawned processes), the evaluations, checkpoints and the
result. The module docstring of :mod:`scaffolding.agents.raa3c` describes all of it."""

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
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import torch

from scaffolding import _cli
from scaffolding._common import atomic_write
from scaffolding._native import CheckpointError, InvalidConfigError, ScaffoldingError
from scaffolding.agents import rundir
from scaffolding.agents.checkpoints import load_checkpoint, save_checkpoint
from scaffolding.agents.devices import Device, resolve
from scaffolding.agents.finite import check_finite
from scaffolding.agents.raa3c.loss import (
    Buffer,
    SharedAdam,
    buffer_loss,
    learning_rate,
    worker_gradients,
)
from scaffolding.agents.raa3c.network import (
    POLICY,
    RAA3C,
    Forward,
    Shape,
    export_policy,
    image_tensor,
    make_env,
    mask_tensor,
    sample_actions,
)

CHECKPOINT = "checkpoint.pt"
RESULT = "result.json"
CONTEXT_SIZES = ("10", "20", "40", "none")
#: The video formats of ``--video``: MP4 by imageio-ffmpeg, GIF by Pillow.
VIDEO_SUFFIXES = (".mp4", ".gif")


@dataclass
class Args:
    """The arguments of one RAA3C run (defaults: Tab. B.10 and §11.1)."""

    episodes: int = 8000
    """training episodes of each worker (§11.1 with its footnote 4: 8000, ≤ 8·10⁵ steps per
    worker)"""
    glimpses: int = 6
    """glimpses per environment step (the first at a random location)"""
    seed: int = 1
    """seed of every random stream (weights, workers, evaluation)"""
    logdir: str | None = None
    """directory for TensorBoard scalars, the checkpoint, the policy and result.json"""
    workers: int = 8
    """workers, each with its own environment and experience buffer"""
    mode: Literal["lockstep", "async"] = "lockstep"
    """lockstep: the workers step together in one process with one snapshot of the master
    (batched passes, reproducible); async: one spawned process per worker, the thesis'
    interleaving"""
    device: Device = "auto"
    """where the lockstep network runs: auto (the GPU if torch sees one), cpu or cuda (the
    asynchronous workers run on the CPU)"""
    threads: int = 0
    """torch threads of the lockstep process (0: torch's default; asynchronous workers: 1
    each)"""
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
    """learning rate decay factor δ, applied every lr_decay_episodes episodes of a worker"""
    lr_decay_episodes: int = 5
    """a worker's episodes T between two decays of its learning rate"""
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
    """episodes τ of a worker between two copies of the master model into it"""
    sigma_min: float = 0.01
    """added to the softplus of σ: ζ_μ grows as 1/σ², a floor keeps it finite"""
    eval_points: int = 11
    """evaluations of ⟨R⟩ spread evenly over the run, the first before training (§11.1: 11)"""
    eval_episodes: int = 100
    """episodes per evaluation"""
    window: int = 100
    """training episodes (of all workers) per window of the logged training ⟨R⟩"""
    checkpoint_every: int = 20
    """episodes of each worker between checkpoints (one is always written at the end)"""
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
    "device",
    "threads",
    "progress",
    "logdir",
    "checkpoint_every",
    "play",
    "video",
    "play_episodes",
}


#: What a checkpoint holds (:func:`_state`).
_CHECKPOINT_KEYS = ("args", "episodes", "curve", "windows", "pending", "model", "optimizer")


def check_args(args: Args) -> str | None:
    """What is wrong with ``args``, or ``None``."""
    counts = ("episodes", "glimpses", "workers", "lr_decay_episodes", "buffer", "sync_every")
    for name in (*counts, "eval_points", "eval_episodes", "window", "checkpoint_every"):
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
    if args.mode not in ("lockstep", "async"):
        return "--mode must be lockstep or async"
    if args.threads < 0:
        return "--threads must be at least 0"
    if problem := rundir.check_resume(args):
        return problem
    if args.video is not None and args.play is None:
        return "--video needs --play"
    if args.play_episodes < 1:
        return "--play-episodes must be at least 1"
    return None


def run_device(args: Args) -> torch.device:
    """The device of the run: ``--device``, resolved; the asynchronous workers' is the CPU."""
    if args.mode == "async":
        if args.device == "cuda":
            raise InvalidConfigError("--device cuda: the asynchronous workers run on the CPU")
        return torch.device("cpu")
    return resolve(args.device)


def evaluation_points(args: Args) -> list[int]:
    """The episodes of each worker after which ⟨R⟩ is evaluated: ``--eval-points`` points
    evenly from 0 to ``--episodes`` (§11.1: 0, 800, …, 8000), or the end alone for one."""
    n, episodes = args.eval_points, args.episodes
    if n == 1:
        return [episodes]
    return sorted({i * episodes // (n - 1) for i in range(n)})


def _streams(seed: int, worker: int, episode: int) -> tuple[torch.Generator, int]:
    """The random streams of a worker's training episode: its glimpses' and actions'
    generator and the seed of its start task; the same in both modes."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, worker, episode)))
    generator = torch.Generator().manual_seed(int(rng.integers(2**63)))
    return generator, int(rng.integers(2**31))


# ---------------------------------------------------------------------------------------------
# Evaluating


def evaluate(
    model: RAA3C, episodes: int, seed: Sequence[int], device: torch.device | None = None
) -> tuple[list[float], list[bool], list[int]]:
    """Returns, successes and lengths of ``episodes`` episodes of the stochastic policy, run
    side by side in batched passes. The streams derive from ``seed`` alone: every evaluation
    of a run sees the same start tasks."""
    device = device or next(model.parameters()).device
    rng = np.random.default_rng(list(seed))
    generator = torch.Generator().manual_seed(int(rng.integers(2**63)))
    envs = [make_env() for _ in range(episodes)]
    returns, lengths = [0.0] * episodes, [0] * episodes
    successes = [False] * episodes
    current = [env.reset(seed=int(rng.integers(2**31))) for env in envs]
    active = list(range(episodes))
    with torch.no_grad():
        while active:
            obs = np.stack([current[i][0] for i in active])
            infos = [current[i][1] for i in active]
            out = model(image_tensor(obs, device), mask_tensor(infos, device), generator)
            still = []
            for i, action in zip(active, sample_actions(out.logits, generator), strict=True):
                obs_i, reward, terminated, truncated, info = envs[i].step(action)
                returns[i] += float(reward)
                lengths[i] += 1
                current[i] = (obs_i, info)
                if terminated or truncated:
                    successes[i] = bool(terminated)
                else:
                    still.append(i)
            active = still
    for env in envs:
        env.close()
    return returns, successes, lengths


# ---------------------------------------------------------------------------------------------
# What both modes share: an episode's statistics, the coordinator's records


_SUMS = ("policy", "location", "value", "entropy", "sigma")


@dataclass
class EpisodeStats:
    """What a training episode reports (losses averaged over its updates)."""

    worker: int
    episode: int
    sums: dict[str, float] = field(default_factory=lambda: dict.fromkeys(_SUMS, 0.0))
    """the losses, entropy and σ, summed over the updates"""
    updates: int = 0
    reward: float = 0.0
    length: int = 0
    success: bool = False
    learning_rate: float = 0.0

    def add(self, losses: dict[str, float], sigma: float, lr: float) -> None:
        """One update's losses, σ and learning rate."""
        for name, value in losses.items():
            self.sums[name] += value
        self.sums["sigma"] += sigma
        self.updates += 1
        self.learning_rate = lr

    def report(self) -> dict[str, Any]:
        """The statistics the coordinator records."""
        stats: dict[str, Any] = {k: v / max(self.updates, 1) for k, v in self.sums.items()}
        stats.update(
            worker=self.worker,
            episode=self.episode,
            reward=self.reward,
            length=self.length,
            success=self.success,
            learning_rate=self.learning_rate,
        )
        return stats


def _loss_values(losses: Any, index: int) -> dict[str, float]:
    names = ("policy", "location", "value", "entropy")
    return {n: float(getattr(losses, n)[index].detach()) for n in names}


@dataclass
class Progress:
    """What the coordinator accumulates (and a checkpoint holds)."""

    curve: list[dict[str, Any]] = field(default_factory=list)
    """⟨R⟩ of the evaluations, at each worker's episode count"""
    windows: list[dict[str, Any]] = field(default_factory=list)
    """⟨R⟩ of each --window training episodes"""
    pending: list[float] = field(default_factory=list)
    """rewards of the training episodes since the last window"""
    recorded: int = 0
    """training episodes (of all workers) recorded"""


def _evaluate(
    model: RAA3C, args: Args, episode: int, progress: Progress, writer: Any, device: torch.device
) -> None:
    returns, successes, lengths = evaluate(model, args.eval_episodes, (args.seed, 2), device)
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
    progress.recorded += 1
    step = progress.recorded  # episodes of all workers
    progress.pending.append(float(stats["reward"]))
    if len(progress.pending) >= args.window:
        mean = sum(progress.pending) / len(progress.pending)
        progress.windows.append({"episode": step, "mean_reward": mean})
        progress.pending = []
        if writer is not None:
            writer.add_scalar("train/mean_reward", mean, step)
    if writer is not None:
        for key in ("policy", "location", "value"):
            writer.add_scalar(f"loss/{key}", stats[key], step)
        for key in ("entropy", "sigma", "learning_rate", "length", "reward"):
            writer.add_scalar(f"train/{key}", stats[key], step)


def _state(
    args: Args, episodes: int, progress: Progress, model: RAA3C, optimizer: SharedAdam
) -> dict[str, Any]:
    """The checkpoint: arguments, each worker's finished episodes, curves, the master model
    and the Adam state (with its step counts), on the CPU. No random stream is in it: the
    evaluations seed their own, the workers' derive from (seed, worker, episode)."""
    return {
        "args": dataclasses.asdict(args),
        "episodes": episodes,
        "curve": list(progress.curve),
        "windows": list(progress.windows),
        "pending": list(progress.pending),
        "model": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "optimizer": _clone(optimizer.state_dict()),
    }


def _clone(value: Any) -> Any:
    """A deep copy of a state dict's tensors on the CPU (so that saving does not race the
    workers)."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().clone()
    if isinstance(value, dict):
        return {k: _clone(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clone(v) for v in value]
    return value


def restore(
    state: dict[str, Any], args: Args, model: RAA3C, optimizer: SharedAdam, progress: Progress
) -> int:
    """Loads a checkpoint of a run with the same arguments into the model and optimiser (in
    place) and ``progress``; returns the episodes each worker had finished. A checkpoint of
    other arguments is a :class:`scaffolding.CheckpointError`."""
    saved = state["args"]
    changed = [
        k for k, v in dataclasses.asdict(args).items() if k not in _RESUMABLE and saved.get(k) != v
    ]
    if changed:
        raise CheckpointError(f"the checkpoint was made with other arguments: {changed}")
    model.load_state_dict(state["model"])
    optimizer.restore(state["optimizer"])
    progress.curve = list(state["curve"])
    progress.windows = list(state["windows"])
    progress.pending = list(state["pending"])
    episodes = int(state["episodes"])
    progress.recorded = episodes * args.workers
    return episodes


# ---------------------------------------------------------------------------------------------
# The lockstep workers


@dataclass
class _Ready:
    """A complete buffer whose update is due, and the episode it belongs to."""

    buffer: Buffer
    stats: EpisodeStats
    last: bool
    """the episode's last buffer: its statistics are reported after the update"""


@dataclass
class _Run:
    """A worker's current episode in lockstep."""

    stats: EpisodeStats
    generator: torch.Generator
    obs: Any
    info: dict[str, Any]
    buffer: Buffer


class Lockstep:
    """The W workers stepping together in one process: one acting pass over their images per
    step, and one replay with each worker's own gradient for the buffers complete at a step,
    applied to the master one worker after another (in worker order) at each worker's
    learning rate. Every τ episodes of theirs all workers copy the master at once."""

    def __init__(
        self,
        args: Args,
        master: RAA3C,
        optimizer: SharedAdam,
        device: torch.device,
        report: Callable[[dict[str, Any]], None],
    ) -> None:
        self.args, self.master, self.optimizer, self.device = args, master, optimizer, device
        self.report = report
        self.snapshot = RAA3C(master.shape).to(device)
        self.envs = [make_env() for _ in range(args.workers)]
        self.env_steps = 0

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def round(self, first: int, end: int) -> None:
        """Each worker's episodes ``first … end − 1`` with the master copied at the start."""
        self.snapshot.load_state_dict(self.master.state_dict())
        runs: list[_Run | None] = [self._start(w, first) for w in range(self.args.workers)]
        ready: list[_Ready] = []
        waiting: dict[int, _Ready] = {}  # full buffers whose bootstrap is the next pass's value
        finals: list[tuple[_Ready, Any, dict[str, Any], torch.Generator]] = []  # truncated
        while True:
            # Rows: the truncated episodes' last states (their bootstrap values), then every
            # running worker's current state.
            rows = [(f[1], f[2], f[3]) for f in finals]
            acting = [(w, r) for w, r in enumerate(runs) if r is not None]
            rows += [(r.obs, r.info, r.generator) for _, r in acting]
            out: Forward | None = None
            if rows:
                images = image_tensor(np.stack([o for o, _, _ in rows]), self.device)
                masks = mask_tensor([i for _, i, _ in rows], self.device)
                with torch.no_grad():
                    out = self.snapshot(images, masks, [g for _, _, g in rows])
                values = out.value.tolist()
                for (final, *_), value in zip(finals, values, strict=False):
                    final.buffer.bootstrap = value
                    ready.append(final)
                for (w, _), value in zip(acting, values[len(finals) :], strict=True):
                    if w in waiting:
                        waiting[w].buffer.bootstrap = value
                        ready.append(waiting.pop(w))
            if ready:
                self._update(ready)
            ready, finals = [], []
            if out is None:
                return
            if not acting:
                continue
            offset = len(rows) - len(acting)
            logits = out.logits[offset:]
            actions = sample_actions(logits, [r.generator for _, r in acting])
            for i, ((w, run), action) in enumerate(zip(acting, actions, strict=True)):
                row = offset + i
                obs, reward, terminated, truncated, info = self.envs[w].step(action)
                what = f"episode {run.stats.episode} of worker {w}"
                check_finite(obs, f"the observation of {what}", run.stats.length + 1)
                check_finite(float(reward), f"the reward of {what}", run.stats.length + 1)
                b = run.buffer
                b.images.append(images[row : row + 1])
                b.masks.append(masks[row : row + 1])
                b.locations.append(out.locations[row : row + 1])
                b.actions.append(action)
                b.rewards.append(float(reward))
                run.stats.reward += float(reward)
                run.stats.length += 1
                self.env_steps += 1
                done = terminated or truncated
                if len(b) >= self.args.buffer or done:
                    entry = _Ready(b, run.stats, done)
                    if terminated:
                        ready.append(entry)
                    elif truncated:  # the image does not show the step limit: bootstrap
                        finals.append((entry, obs, info, run.generator))
                    else:
                        waiting[w] = entry
                    run.buffer = Buffer(run.stats.episode)
                if done:
                    run.stats.success = bool(terminated)
                    episode = run.stats.episode + 1
                    runs[w] = self._start(w, episode) if episode < end else None
                else:
                    run.obs, run.info = obs, info

    def _start(self, worker: int, episode: int) -> _Run:
        generator, seed = _streams(self.args.seed, worker, episode)
        obs, info = self.envs[worker].reset(seed=seed)
        check_finite(obs, f"the first observation of episode {episode} of worker {worker}", 0)
        stats = EpisodeStats(worker, episode)
        return _Run(stats, generator, obs, info, Buffer(episode))

    def _update(self, ready: list[_Ready]) -> None:
        """The due buffers' gradients from one replay at the snapshot, applied in worker
        order."""
        ready.sort(key=lambda r: r.stats.worker)
        grads, losses, sigmas = worker_gradients(
            self.snapshot, [r.buffer for r in ready], self.args, self.device
        )
        parameters = list(self.snapshot.parameters())
        sigma = sigmas.tolist()
        for i, entry in enumerate(ready):
            lr = learning_rate(self.args, entry.buffer.episode)
            self.optimizer.apply(self.master, [grads[i].get(p) for p in parameters], lr)
            entry.stats.add(_loss_values(losses, i), sigma[i], lr)
            if entry.last:
                self.report(entry.stats.report())


# ---------------------------------------------------------------------------------------------
# The asynchronous workers


@dataclass
class Shared:
    """What the coordinator and the asynchronous workers share."""

    model: RAA3C
    optimizer: SharedAdam
    lock: Any
    """held while the master model or the optimiser is read or written"""
    finished: Any
    """each worker's finished episodes (a multiprocessing.Array)"""
    env_steps: Any
    """environment steps taken in training"""
    saved: Any
    """each worker's episodes the last checkpoint holds: a worker starts the episode after a
    checkpoint's only once the checkpoint is written"""
    messages: Any
    """a queue of the workers' reports to the coordinator"""


def _worker(rank: int, args: Args, shared: Shared, first: int) -> None:
    """One asynchronous worker: its episodes ``first … args.episodes − 1`` (or until the
    coordinator is gone). The package's own errors reach the coordinator as themselves."""
    try:
        torch.set_num_threads(1)
        _work(rank, args, shared, first)
        shared.messages.put(("done", rank, None))
    except BaseException as error:
        own = error if isinstance(error, ScaffoldingError) else None
        shared.messages.put(("error", rank, (own, traceback.format_exc())))
        raise


def _work(rank: int, args: Args, shared: Shared, first: int) -> None:
    env = make_env()
    local = RAA3C(shared.model.shape)
    since_sync = args.sync_every
    for episode in range(first, args.episodes):
        waited = False
        while _checkpoint_after(episode, args) and episode > first and shared.saved.value < episode:
            _exit_if_orphaned()
            waited = True
            time.sleep(0.002)
        if since_sync >= args.sync_every or waited:
            with _locked(shared):
                local.load_state_dict(shared.model.state_dict())
            since_sync = 0
        since_sync += 1
        generator, seed = _streams(args.seed, rank, episode)
        obs, info = env.reset(seed=seed)
        stats = _episode(
            local, env, obs, info, args, shared, generator, EpisodeStats(rank, episode)
        )
        with _locked(shared):
            shared.finished[rank] += 1
            shared.env_steps.value += stats["length"]
        shared.messages.put(("episode", rank, stats))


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
    """Whether a checkpoint is written once every worker has finished ``episodes``."""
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
    stats: EpisodeStats,
) -> dict[str, Any]:
    """Runs an asynchronous worker's training episode with updates every ``args.buffer``
    steps; its statistics. A NaN or infinity in an observation or a reward is a
    :class:`scaffolding.NonFiniteInputError` at the step where it enters."""
    device = torch.device("cpu")
    what = f"episode {stats.episode} of worker {stats.worker}"
    buffer = Buffer(stats.episode)
    terminated = truncated = False
    check_finite(obs, f"the first observation of {what}", 0)
    ahead: Forward | None = None  # the pass over ``obs`` made for a bootstrap, which then acts
    while not (terminated or truncated):
        image, mask = image_tensor(obs), mask_tensor(info)
        if ahead is None:
            with torch.no_grad():
                out = local(image, mask, [generator])
        else:
            out, ahead = ahead, None
        action = sample_actions(out.logits, [generator])[0]
        obs, reward, terminated, truncated, info = env.step(action)
        check_finite(obs, f"the observation of {what}", stats.length + 1)
        check_finite(float(reward), f"the reward of {what}", stats.length + 1)
        buffer.images.append(image)
        buffer.masks.append(mask)
        buffer.locations.append(out.locations)
        buffer.actions.append(action)
        buffer.rewards.append(float(reward))
        stats.reward += float(reward)
        stats.length += 1
        if len(buffer) < args.buffer and not (terminated or truncated):
            continue
        if not terminated:
            # The local model changes only between episodes: this pass is the next step's.
            with torch.no_grad():
                ahead = local(image_tensor(obs), mask_tensor(info), [generator])
            buffer.bootstrap = float(ahead.value)
        losses, sigma = buffer_loss(local, buffer, args, device)
        local.zero_grad(set_to_none=True)
        losses.total(args.entropy).sum().backward()  # type: ignore[no-untyped-call, unused-ignore]
        lr = learning_rate(args, stats.episode)
        with _locked(shared):
            shared.optimizer.apply(shared.model, [p.grad for p in local.parameters()], lr)
        stats.add(_loss_values(losses, 0), float(sigma), lr)
        buffer = Buffer(stats.episode)
    stats.success = bool(terminated)
    return stats.report()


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


# ---------------------------------------------------------------------------------------------
# Training


def train(args: Args) -> dict[str, Any]:
    """Trains one RAA3C with ``args.workers`` workers (in lockstep or asynchronous) and
    returns the result."""
    problem = check_args(args)
    if problem:
        raise InvalidConfigError(problem)
    device = run_device(args)
    if args.mode == "async":
        torch.set_num_threads(1)
    elif args.threads:
        torch.set_num_threads(args.threads)
    started = time.monotonic()
    torch.manual_seed(args.seed)  # the initial weights, drawn on the CPU

    env = make_env()
    n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
    env.close()
    model = RAA3C(Shape.of(args, n_actions)).to(device)
    if args.mode == "async":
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
    evaluated = progress.curve[-1]["episode"] if progress.curve else -1
    points = [p for p in evaluation_points(args) if p > evaluated]
    writer = rundir.tensorboard(args.logdir)
    total = args.episodes * args.workers
    bar = _cli.progress(total, "raa3c", enabled=args.progress, initial=done * args.workers)
    with bar:
        if points and points[0] <= done < args.episodes:
            _evaluate(model, args, done, progress, writer, device)
            points = [p for p in points if p > done]
        training_started = time.monotonic()
        run = _train_lockstep if args.mode == "lockstep" else _train_async
        episodes, steps = run(args, model, optimizer, device, done, progress, writer, bar, points)
        training_seconds = time.monotonic() - training_started
    if not progress.curve or progress.curve[-1]["episode"] != episodes:
        _evaluate(model, args, episodes, progress, writer, device)
    if logdir is not None:
        save_checkpoint(_state(args, episodes, progress, model, optimizer), logdir / CHECKPOINT)
        export_policy(model, logdir / POLICY)
    if writer is not None:
        writer.close()
    best = max(progress.curve, key=lambda p: p["mean_reward"])
    result = {
        "glimpses": args.glimpses,
        "episodes": episodes,
        "total_episodes": episodes * args.workers,
        "seed": args.seed,
        "workers": args.workers,
        "mode": args.mode,
        "device": str(device),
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
        "episodes_per_hour": (episodes - done) * args.workers * 3600 / training_seconds
        if steps
        else 0.0,
        "wall_seconds": time.monotonic() - started,
    }
    if logdir is not None:
        with atomic_write(logdir / RESULT, "w") as f:
            f.write(json.dumps(result, indent=1) + "\n")
    return result


def _train_lockstep(
    args: Args,
    model: RAA3C,
    optimizer: SharedAdam,
    device: torch.device,
    done: int,
    progress: Progress,
    writer: Any,
    bar: Any,
    points: list[int],
) -> tuple[int, int]:
    """Rounds of τ episodes per worker (the last one shorter), evaluating and checkpointing
    between them; each worker's finished episodes and the environment steps."""

    def report(stats: dict[str, Any]) -> None:
        _record_episode(stats, args, progress, writer)
        bar.update()

    lockstep = Lockstep(args, model, optimizer, device, report)
    logdir = Path(args.logdir) if args.logdir is not None else None
    try:
        while done < args.episodes:
            end = min(args.episodes, (done // args.sync_every + 1) * args.sync_every)
            lockstep.round(done, end)
            crossed = done // args.checkpoint_every < end // args.checkpoint_every
            done = end
            if points and points[0] <= done < args.episodes:
                _evaluate(model, args, done, progress, writer, device)
                points = [p for p in points if p > done]
            if logdir is not None and crossed and done < args.episodes:
                state = _state(args, done, progress, model, optimizer)
                save_checkpoint(state, logdir / CHECKPOINT)
    finally:
        lockstep.close()
    return done, lockstep.env_steps


def _train_async(
    args: Args,
    model: RAA3C,
    optimizer: SharedAdam,
    device: torch.device,
    done: int,
    progress: Progress,
    writer: Any,
    bar: Any,
    points: list[int],
) -> tuple[int, int]:
    """Spawned workers against the master model and Adam in shared memory; the coordinator
    records their episodes, evaluates when the workers together have finished a point's
    episodes, and writes a checkpoint when each has finished a multiple of
    ``--checkpoint-every`` (they wait for it)."""
    # Fresh interpreters; torch's reductions share the tensors' memory with them.
    context = multiprocessing.get_context("spawn")
    shared = Shared(
        model,
        optimizer,
        context.Lock(),
        context.Array("q", [done] * args.workers),
        context.Value("q", 0),
        context.Value("q", done),
        context.Queue(),
    )
    logdir = Path(args.logdir) if args.logdir is not None else None
    next_checkpoint = (done // args.checkpoint_every + 1) * args.checkpoint_every
    workers = []
    if done < args.episodes:
        workers = [
            context.Process(target=_worker, args=(rank, args, shared, done), daemon=True)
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
            finished = list(shared.finished)
            if points and points[0] * args.workers <= sum(finished) and points[0] < args.episodes:
                _evaluate(_snapshot(shared), args, points[0], progress, writer, device)
                points = [p for p in points if p * args.workers > sum(finished)]
            due = logdir is not None and _checkpoint_after(next_checkpoint, args)
            if due and min(finished) >= next_checkpoint:  # every worker waits for it
                assert logdir is not None
                with shared.lock:
                    state = _state(args, next_checkpoint, progress, model, optimizer)
                save_checkpoint(state, logdir / CHECKPOINT)
                shared.saved.value = next_checkpoint
                next_checkpoint += args.checkpoint_every
    finally:
        for w in workers:
            if w.is_alive():
                w.terminate()
            w.join()
    return min(shared.finished), int(shared.env_steps.value)
