"""The Python side of the Rust RAA3C runtime's equality test (``tests/policy_equality.rs``).

``python py/tests/raa3c_reference.py OUT`` builds a randomly initialised
:class:`scaffolding.agents.raa3c.RAA3C` (its He-normal weights, biases uniform in ±0.1 so
that every tensor matters), exports it with :func:`scaffolding.agents.raa3c.export_policy`
(``OUT/policy/``), records agent images of Tool-Centered worlds taking random valid actions,
and writes what PyTorch computes on them at fixed glimpse locations:

* ``images.npy`` (float32, ``(n, 84, 84)``), ``masks.npy`` (bool, ``(n, actions)``),
  ``locations.npy`` (float32, ``(n, S, 2)``, uniform in [-1, 1]², some on the border);
* ``patches.npy`` (float32, ``(n, S, 200)``): :func:`scaffolding.agents.raa3c.glimpse` at
  those locations;
* ``probabilities.npy`` ``(n, actions)``, ``values.npy`` ``(n,)``, ``mu.npy`` and
  ``sigma.npy`` ``(n, S − 1, 2)`` (the location network's output before glimpses 2 … S);
* ``evaluation.json``: :func:`evaluate` of ``--episodes`` episodes from ``--seed``, the
  episodes ``scaffolding evaluate --policy OUT`` runs (``--sample``: drawn actions and
  locations, else greedy).

:func:`act` is the RAA3C's acting pass glimpse by glimpse, built from the model's own modules
(checked against the model's forward pass at the same locations), with its random draws taken
from :func:`uniforms`, the counter-based stream the Rust runtime uses (``policy::uniform``):
SplitMix64 over the path ``(DRAWS, episode, step, j)`` under the seed, the top 24 bits
times 2⁻²⁴. Of a step's 2·S + 1 uniforms, pair ``s`` places glimpse ``s`` (``2u − 1`` for the
first, the truncated normal's inverse distribution function for the others) and the last
draws the action (the first with p > 0 whose cumulative sum in float64 exceeds ``u``·Σp).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as F
from torch import nn

from scaffolding._native import Batch
from scaffolding.agents import raa3c
from scaffolding.agents.evaluation import WIDTH, batch_step, chunks, play, summary
from scaffolding.agents.masks import allowed

SCENARIO = "tool-centered"
DRAWS = 0x5241_4133
"""The stream of the policy's draws under the evaluation's seed (``evaluation::DRAWS``)."""

_GAMMA = np.uint64(0x9E3779B97F4A7C15)


def _mix(seed: npt.NDArray[np.uint64], index: npt.NDArray[np.uint64]) -> npt.NDArray[np.uint64]:
    """``seeding::derive_seed``'s step, on arrays (uint64 arithmetic wraps)."""
    z = seed ^ ((index + np.uint64(1)) * _GAMMA)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    out: npt.NDArray[np.uint64] = z ^ (z >> np.uint64(31))
    return out


def uniforms(seed: int, episodes: npt.ArrayLike, steps: npt.ArrayLike, count: int) -> np.ndarray:
    """``(rows, count)`` float32 uniforms in [0, 1): row ``i``, column ``j`` is
    ``policy::uniform(seed, [DRAWS, episodes[i], steps[i], j])``."""
    episodes = np.asarray(episodes, dtype=np.uint64)
    steps = np.asarray(steps, dtype=np.uint64)
    rows = len(episodes)
    base = np.full(rows, seed, dtype=np.uint64)
    base = _mix(base, np.full(rows, DRAWS, dtype=np.uint64))
    base = _mix(_mix(base, episodes), steps)
    j = np.arange(count, dtype=np.uint64)
    bits = _mix(np.repeat(base[:, None], count, axis=1), np.broadcast_to(j, (rows, count)))
    return ((bits >> np.uint64(40)).astype(np.float32) * np.float32(2.0**-24)).astype(np.float32)


def _lstm_step(
    cell: nn.LSTMCell, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor] | None
) -> tuple[torch.Tensor, torch.Tensor]:
    """``cell``'s step as the RAA3C takes it (gates i, f, g, o; a zero state's products
    skipped)."""
    gates = F.linear(x, cell.weight_ih, cell.bias_ih + cell.bias_hh)
    if state is not None:
        gates = gates + F.linear(state[0], cell.weight_hh)
    i, f, g, o = gates.chunk(4, dim=1)
    c = torch.sigmoid(i) * torch.tanh(g)
    if state is not None:
        c = c + torch.sigmoid(f) * state[1]
    return torch.sigmoid(o) * torch.tanh(c), c


def _truncated_normal(mu: torch.Tensor, sigma: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """:func:`scaffolding.agents.raa3c.sample_location` at the given uniforms."""
    low = torch.special.ndtr((-1 - mu) / sigma)
    high = torch.special.ndtr((1 - mu) / sigma)
    p = low + u * (high - low)
    return (mu + sigma * torch.special.ndtri(p)).clamp(-1.0, 1.0)


def act(
    model: raa3c.RAA3C,
    images: torch.Tensor,
    masks: torch.Tensor,
    *,
    locations: torch.Tensor | None = None,
    draws: torch.Tensor | None = None,
    sample: bool = True,
) -> dict[str, torch.Tensor]:
    """The acting pass over ``images`` ``(B, 84, 84)``: the glimpses at ``locations``
    ``(B, S, 2)``, or placed by ``draws`` ``(B, 2·S)`` (see the module docs; the later ones
    drawn when ``sample``, else at μ). Returns the masked ``logits``, ``probabilities``,
    ``value``, ``locations`` ``(B, S, 2)``, ``mu`` and ``sigma`` ``(B, S − 1, 2)``."""
    shape = model.shape
    batch, count = images.shape[0], shape.glimpses
    states: list[tuple[torch.Tensor, torch.Tensor] | None] = [None, None, None]
    if model.context is not None:
        small = F.adaptive_avg_pool2d(images[:, None], shape.context_size)
        start = F.relu(model.context(small.flatten(1)))
        states[shape.context_init - 1] = (start, start)

    def uniform(s: int) -> torch.Tensor:
        if locations is not None:
            return locations[:, s]
        assert draws is not None
        return draws[:, 2 * s : 2 * s + 2] * 2.0 - 1.0

    current = uniform(0)
    placed, mus, sigmas = [current], [], []
    top = images.new_zeros(0)
    for s in range(count):
        features = model.glimpse(raa3c.glimpse(images, current, shape.eta), current)
        states[0] = _lstm_step(model.lstm1, features, states[0])
        states[1] = _lstm_step(model.lstm2, F.relu(states[0][0]), states[1])
        h2 = F.relu(states[1][0])
        if s + 1 == count:
            top = h2
            break
        if shape.random_locations:
            current = uniform(s + 1)
        else:
            states[2] = _lstm_step(model.lstm3, h2, states[2])
            mu, sigma = model.location(states[2][0])
            mus.append(mu)
            sigmas.append(sigma)
            if locations is not None:
                current = locations[:, s + 1]
            elif not sample:
                current = mu
            else:
                assert draws is not None
                current = _truncated_normal(mu, sigma, draws[:, 2 * s + 2 : 2 * s + 4])
        placed.append(current)
    logits = model.policy(top).masked_fill(~allowed(masks), -math.inf)
    empty = images.new_zeros(batch, 0, 2)
    return {
        "logits": logits,
        "probabilities": torch.softmax(logits, dim=1),
        "value": model.value(top).squeeze(1),
        "locations": torch.stack(placed, dim=1),
        "mu": torch.stack(mus, dim=1) if mus else empty,
        "sigma": torch.stack(sigmas, dim=1) if sigmas else empty,
    }


def sample_actions(probabilities: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Per row, ``policy::sample_action``: the first action with p > 0 whose cumulative sum
    (float64, in index order) exceeds ``u``·Σp, else the last with p > 0."""
    p = probabilities.astype(np.float64)
    cumulative = np.cumsum(np.where(p > 0, p, 0.0), axis=1)
    threshold = u.astype(np.float64) * cumulative[:, -1]
    hit = (p > 0) & (cumulative > threshold[:, None])
    last = p.shape[1] - 1 - np.argmax((p > 0)[:, ::-1], axis=1)
    return np.where(hit.any(axis=1), np.argmax(hit, axis=1), last).astype(np.int64)


def evaluate(
    model: raa3c.RAA3C, *, env: Mapping[str, Any], episodes: int, seed: int, sample: bool
) -> dict[str, Any]:
    """The episodes of ``scaffolding evaluate --policy DIR [--sample]``: those of
    :func:`scaffolding.agents.evaluation.play` in ``min(episodes, WIDTH)`` worlds of
    ``Batch(n=width, seed=seed)``, one acting pass per chunk of worlds and step (the Rust
    runtime's chunks); their summary
    (the CLI's keys)."""
    start = time.perf_counter()
    width = min(episodes, WIDTH)
    count = model.shape.glimpses
    batch = Batch(n=width, scenario=SCENARIO, seed=seed, **dict(env))
    batch.reset([None] * width)

    def choose(episode: np.ndarray, steps: np.ndarray) -> np.ndarray:
        assert batch.images is not None
        images = torch.from_numpy(np.ascontiguousarray(batch.images[..., 0]))
        masks = torch.from_numpy(batch.action_mask.copy())
        u = torch.from_numpy(uniforms(seed, episode, steps, 2 * count + 1))
        outs = [
            act(model, images[rows], masks[rows], draws=u[rows, : 2 * count], sample=sample)
            for rows in chunks(width)
        ]
        if sample:
            probabilities = torch.cat([out["probabilities"] for out in outs]).numpy()
            return sample_actions(probabilities, u[:, 2 * count].numpy())
        chosen: np.ndarray = torch.cat([out["logits"] for out in outs]).numpy().argmax(axis=1)
        return chosen

    with torch.no_grad():
        runs = play(batch_step(batch), choose, width=width, episodes=episodes)
    return summary(runs, width, time.perf_counter() - start)


def observations(n: int, env: Mapping[str, Any], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` agent images ``(n, 84, 84)`` and masks of 100 worlds taking random valid
    actions."""
    worlds = min(n, 100)
    batch = Batch(n=worlds, scenario=SCENARIO, seed=seed, **dict(env))
    batch.reset([None] * worlds)
    rng = np.random.default_rng(seed)
    images, masks = [], []
    while len(images) * worlds < n:
        images.append(batch.images[..., 0].copy())
        masks.append(batch.action_mask.copy())
        batch.step((rng.random(masks[-1].shape) + masks[-1]).argmax(axis=1))
    return np.concatenate(images)[:n], np.concatenate(masks)[:n]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--observations", type=int, default=1000)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--glimpses", type=int, default=4)
    parser.add_argument("--context-size", type=int, default=40, help="0: none")
    parser.add_argument("--context-init", type=int, default=3)
    parser.add_argument("--random-locations", action="store_true")
    parser.add_argument("--greedy", action="store_true", help="evaluate greedily")
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(2)
    n_actions = 10
    shape = raa3c.Shape(
        n_actions,
        args.glimpses,
        0.8,
        args.context_size,
        args.context_init,
        args.random_locations,
        0.01,
    )
    model = raa3c.RAA3C(shape)
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith("bias") or "bias_" in name:
                p.uniform_(-0.1, 0.1)
    model.eval()
    raa3c.export_policy(model, args.out / "policy")
    card = json.loads((args.out / "policy" / "card.json").read_text())
    env = card["env"]["arguments"]

    images, masks = observations(args.observations, env, args.seed)
    rng = np.random.default_rng(args.seed + 1)
    locations = rng.uniform(-1, 1, size=(len(images), args.glimpses, 2)).astype(np.float32)
    # Some glimpses on the border and in the corners: patches partly outside the image.
    locations[::7, 0] = np.float32([1.0, -1.0])
    locations[::11, -1] = np.float32([-1.0, 1.0])
    image_t, mask_t = torch.from_numpy(images), torch.from_numpy(masks)
    loc_t = torch.from_numpy(locations)
    with torch.no_grad():
        out = act(model, image_t, mask_t, locations=loc_t)
        # The reference is the model's own function: its forward pass at the same locations.
        own = model(image_t, mask_t, None, loc_t)
        torch.testing.assert_close(out["logits"], own.logits, rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(out["value"], own.value, rtol=1e-5, atol=1e-6)
        patches = torch.stack(
            [raa3c.glimpse(image_t, loc_t[:, s], shape.eta) for s in range(args.glimpses)], 1
        )
    np.save(args.out / "images.npy", images)
    np.save(args.out / "masks.npy", masks)
    np.save(args.out / "locations.npy", locations)
    np.save(args.out / "patches.npy", patches.numpy())
    for key in ("probabilities", "value", "mu", "sigma"):
        np.save(args.out / f"{key}.npy", out[key].numpy())
    if args.episodes:
        summary = evaluate(
            model, env=env, episodes=args.episodes, seed=args.seed, sample=not args.greedy
        )
        (args.out / "evaluation.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
