"""The recurrent attention asynchronous advantage actor-critic (RAA3C, §5.1 and §11 of the
thesis): :mod:`~scaffolding.agents.raa3c.network` (glimpses, the networks, the exported
policy), :mod:`~scaffolding.agents.raa3c.loss` (buffers, eq. 5.1, per-worker gradients, Adam),
:mod:`~scaffolding.agents.raa3c.training` (the arguments, both modes of the workers,
checkpoints) and :mod:`~scaffolding.agents.raa3c.play` (the video).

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
detached LSTM 2), as §5.1 says. The worker's gradient, taken at its copy of the master, is
applied to the master by one Adam for all workers. Workers copy the master every τ = 10 of
their episodes. ``--episodes`` counts each worker's episodes (§11.1 and its footnote 4: 8000
per worker, ≤ 8·10⁵ steps each), and a worker's learning rate follows its own episode count e
(Alg. 6's α_e): α = max(α_min, α0·δ^⌊e/T⌋) (Tab. B.10: α0 = 10⁻⁵, δ = 0.99, T = 5, α_min =
10⁻⁸, γ = 0.99, β = 1, 8 workers). ``--random-locations`` is π_rloc of Tab. 11.1: every glimpse
uniformly random and the location term dropped (β = 0; §11.1 calls this weight η, but
describes eq. 5.1's β).

Two modes run the same network, loss, buffers, learning rates and random streams (worker w's
episode k draws its start task, glimpses and actions from (seed, w, k)):

* ``--mode lockstep`` (the default): the W workers step together in one process. All hold one
  snapshot of the master, copied at once every τ of their episodes (a round; the last one may
  be shorter); each step is one batched acting pass over the W workers' images; the buffers
  complete at a step are replayed in one batched pass whose single backward pass gives each
  worker its own gradient (:class:`scaffolding.agents.raa3c.network.Tape`: every weight's
  gradient Σ dYᵀX split by the worker its rows belong to), and those gradients are applied to
  the master one after another in worker order, each at its worker's learning rate. The
  network runs on ``--device`` (the random numbers are drawn on the CPU, so the streams do not
  depend on it).
* ``--mode async``: Alg. 6's interleaving — one spawned process per worker (fresh
  interpreters, one torch thread each, on the CPU), each copying the master when its own τ
  episodes are done and applying each update as soon as it is computed, the master and the
  whole Adam state (both moments, every step count) in shared memory
  (:class:`scaffolding.agents.raa3c.loss.SharedAdam`).

What lockstep changes against Alg. 6, and only that: (1) the copy time — every worker copies
the master at the same moment, after every worker has finished the round's τ episodes, where
in Alg. 6 each copies when its own τ episodes are done, whatever the others do; (2) the order
of the updates — they are applied at fixed points (after a step's acting pass) in worker order,
where in Alg. 6 the operating system orders them. Each update is still the one Alg. 6 makes
from the same snapshot and the same buffer: a worker's gradient depends only on the weights it
acts with (its copy of the master, unchanged between two copies in both algorithms) and on its
own buffer, and its learning rate only on its own episode count; the batched replay computes
every worker's rows independently (no operation mixes the rows of two workers but the weight
gradient's sum, which the tape splits by worker), and a test holds each worker's batched
gradient to that worker's gradient computed alone. What differs is which snapshot a worker
holds when (all hold the master as it was at the round's start) and the order in which Adam
applies the gradients. In return a lockstep run is reproducible bit for bit on a device, also
with 8 workers, and a killed run resumed from its checkpoint ends with the parameters of an
uninterrupted one.

⟨R⟩ is evaluated ``--eval-points`` times (§11.1: 11), evenly over the run and the first before
training: point i after each worker's ``i·E/(P − 1)`` episodes (E = ``--episodes``, P the
points; 0, 800, …, 8000 for §11.1), that is after ``W·i·E/(P − 1)`` episodes of all workers
together; in lockstep at the end of the round that reaches the point (with E a multiple of
10·τ, exactly there), asynchronously when the workers together have finished ``W·i·E/(P − 1)``.
Each evaluation is ``--eval-episodes`` episodes of the current stochastic policy run side by
side in batched passes, always the same start tasks (§11.1: 100 episodes). A run writes
TensorBoard scalars (``eval/*``, ``train/*``, ``loss/*``; training scalars by episodes of all
workers) when ``tensorboard`` is installed, a checkpoint ``DIR/checkpoint.pt`` every
``--checkpoint-every`` episodes of each worker (atomically; the master model, the Adam state
with its step counts, each worker's episode count, the curve; in lockstep at the end of the
round that reaches it), the policy ``DIR/policy/`` and ``DIR/result.json``, and prints the
result as one JSON object. ``--resume`` continues from the checkpoint with the master model
and optimiser exactly as saved. Asynchronous workers pause at each checkpoint until it is
written and then copy the master, so with one asynchronous worker a run is reproducible too;
with several, the interleaving of their updates is the operating system's, and so is the run
(as the thesis' is).

    python -m scaffolding.agents.raa3c --episodes 8000 --glimpses 6 --seed 1 --logdir DIR
    python -m scaffolding.agents.raa3c --play DIR --video out.mp4

The environment is ``scaffolding/ToolCentered-v0`` (§8.4, §11) in the Target-Tool-Goal
frame with ``obs="image"``, ``normalize_image=True``, r_goal = 1, the contact reward (0.1
once per episode), 100-step episodes and the action noise 0.1 of §8.4.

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

import json
from collections.abc import Sequence
from pathlib import Path

from scaffolding import _cli
from scaffolding.agents import rundir
from scaffolding.agents.checkpoints import load_checkpoint
from scaffolding.agents.raa3c.loss import (
    Batch,
    Buffer,
    Losses,
    SharedAdam,
    advantages_and_returns,
    buffer_loss,
    hybrid_loss,
    learning_rate,
    worker_gradients,
)
from scaffolding.agents.raa3c.network import (
    COARSE,
    ENV_ID,
    GLIMPSE,
    GLIMPSE_UNITS,
    IMAGE,
    LOCATION_UNITS,
    LSTM_UNITS,
    POLICY,
    RAA3C,
    Forward,
    GlimpseNetwork,
    LocationNetwork,
    Shape,
    Tape,
    card,
    export_policy,
    extract_patch,
    glimpse,
    glimpse_centres,
    image_tensor,
    load_policy,
    location_log_prob,
    make_env,
    mask_tensor,
    sample_action,
    sample_actions,
    sample_location,
    uniform_location,
)
from scaffolding.agents.raa3c.play import Frame, draw_frame, play, play_frames, write_video
from scaffolding.agents.raa3c.training import (
    CHECKPOINT,
    CONTEXT_SIZES,
    RESULT,
    VIDEO_SUFFIXES,
    Args,
    EpisodeStats,
    Lockstep,
    Progress,
    Shared,
    check_args,
    evaluate,
    evaluation_points,
    restore,
    run_device,
    train,
)

__all__ = [
    "CHECKPOINT",
    "COARSE",
    "CONTEXT_SIZES",
    "ENV_ID",
    "GLIMPSE",
    "GLIMPSE_UNITS",
    "IMAGE",
    "LOCATION_UNITS",
    "LSTM_UNITS",
    "POLICY",
    "RAA3C",
    "RESULT",
    "VIDEO_SUFFIXES",
    "Args",
    "Batch",
    "Buffer",
    "EpisodeStats",
    "Forward",
    "Frame",
    "GlimpseNetwork",
    "LocationNetwork",
    "Lockstep",
    "Losses",
    "Progress",
    "Shape",
    "Shared",
    "SharedAdam",
    "Tape",
    "advantages_and_returns",
    "buffer_loss",
    "card",
    "check_args",
    "draw_frame",
    "evaluate",
    "evaluation_points",
    "export_policy",
    "extract_patch",
    "glimpse",
    "glimpse_centres",
    "hybrid_loss",
    "image_tensor",
    "learning_rate",
    "load_checkpoint",
    "load_policy",
    "location_log_prob",
    "main",
    "make_env",
    "mask_tensor",
    "parse_args",
    "play",
    "play_frames",
    "restore",
    "sample_action",
    "sample_actions",
    "sample_location",
    "train",
    "uniform_location",
    "worker_gradients",
    "write_video",
]


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Command-line flags from :class:`Args` (``--glimpses 3``, ``--random-locations``),
    parsed by tyro; ``--help`` shows each field's docstring and default. A bad value or
    combination raises :class:`scaffolding._cli.UsageError`, and so does a ``--logdir`` that
    cannot take the run (see :func:`scaffolding._cli.check_logdir`); a ``--device`` the run
    cannot have is an :class:`scaffolding.InvalidConfigError`."""
    args = _cli.parse(Args, argv, module=__name__, doc=__doc__, check=check_args)
    if args.play is None:
        rundir.check_logdir(args, (CHECKPOINT, RESULT, POLICY))
    if args.video is not None:
        # Both files, before the playback: a video and the PNG strip beside it.
        video = Path(args.video)
        _cli.check_output(video, VIDEO_SUFFIXES, force=args.force, flag="--video")
        _cli.check_output(video.with_suffix(".png"), (".png",), force=args.force, flag="--video")
    if args.play is None:
        run_device(args)  # --device cuda without a GPU, or with --mode async
    return args


def main(argv: Sequence[str] | None = None) -> None:
    """The CLI: trains (or plays), prints the result as one JSON line."""
    args = parse_args(argv)
    print(json.dumps(train(args) if args.play is None else play(args)))
