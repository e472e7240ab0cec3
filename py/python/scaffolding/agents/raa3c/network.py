"""The RAA3C's networks (Fig. 5.1): glimpses, the location distribution, the glimpse, memory,
context, location and actor-critic networks, one acting pass over a batch of workers, and the
exported policy (``safetensors`` + card). The module docstring of
:mod:`scaffolding.agents.raa3c` describes all of it."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as F
from torch import nn

from scaffolding._native import PolicyError
from scaffolding.agents.masks import allowed
from scaffolding.agents.policies import FORMAT, VERSION, read_policy, write_policy

if TYPE_CHECKING:
    from scaffolding.agents.raa3c.training import Args

POLICY = "policy"
ENV_ID = "scaffolding/ToolCentered-v0"
IMAGE = 84
GLIMPSE = 10
COARSE = 2
LSTM_UNITS = (512, 128, 64)
GLIMPSE_UNITS = (256, 512)
LOCATION_UNITS = 64

Generators = torch.Generator | Sequence[torch.Generator]
"""One random stream for a whole batch, or one per row (a worker's episode each)."""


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


def uniform(shape: Sequence[int], generator: Generators, device: torch.device) -> torch.Tensor:
    """Uniform numbers in [0, 1) of ``shape`` on ``device``; with one stream per row, row i is
    drawn from ``generator[i]`` alone (so a row's numbers do not depend on the other rows).
    They are drawn on the CPU, so that a run's random streams do not depend on the device."""
    if isinstance(generator, torch.Generator):
        drawn = torch.rand(tuple(shape), generator=generator)
    else:
        row = (1, *shape[1:])
        drawn = torch.cat([torch.rand(row, generator=g) for g in generator])
    return drawn.to(device)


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
    offsets = torch.arange(size, device=images.device)
    start = torch.round(centres - size / 2).to(torch.int64)
    cols = start[:, 0:1] + offsets
    rows = start[:, 1:2] + offsets
    inside = ((rows >= 0) & (rows < height))[:, :, None] & ((cols >= 0) & (cols < width))[:, None]
    pixels = images[
        torch.arange(batch, device=images.device)[:, None, None],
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


def sample_location(mu: torch.Tensor, sigma: torch.Tensor, generator: Generators) -> torch.Tensor:
    """A draw from N(μ, σ²) restricted to [-1, 1] per coordinate, by the inverse distribution
    function (exactly what redrawing until inside gives)."""
    low, high = _interval(mu, sigma)
    p = low + uniform(mu.shape, generator, mu.device) * (high - low)
    x: torch.Tensor = (mu + sigma * torch.special.ndtri(p)).clamp(-1.0, 1.0)
    return x


def location_log_prob(x: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """Log-density of the restricted Gaussian at ``x``, per coordinate."""
    low, high = _interval(mu, sigma)
    normal = -((x - mu) ** 2) / (2 * sigma**2) - torch.log(sigma) - 0.5 * math.log(2 * math.pi)
    return normal - torch.log((high - low).clamp(min=1e-30))


def uniform_location(batch: int, generator: Generators, device: torch.device) -> torch.Tensor:
    """Uniform locations in [-1, 1]²."""
    return uniform((batch, 2), generator, device) * 2.0 - 1.0


# ---------------------------------------------------------------------------------------------
# The per-worker gradients of a batched replay


class Tape:
    """Records every linear map of a replay over the buffers of ``workers`` workers, so that
    one backward pass of the summed loss gives each worker's own gradient.

    Every row of the replay belongs to one worker's buffer and every operation but the linear
    maps' weight products acts row by row, so the gradient of the summed loss with respect to a
    linear map's output rows is, row by row, that of their own worker's loss. A weight's
    gradient for worker w is then Σ dY_wᵀ X_w over the rows of w (all uses of the weight, so
    the recurrent weights' glimpse steps in one product), a bias's Σ dY_w. Rows come in blocks
    of ``workers`` × ``rows`` (a glimpse, or a transition), worker-major within a block."""

    def __init__(self, workers: int, rows: int) -> None:
        self.workers = workers
        self.rows = rows
        self.uses: dict[torch.Tensor, tuple[tuple[torch.Tensor, ...], list[Any]]] = {}

    def linear(
        self, x: torch.Tensor, weight: torch.Tensor, biases: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """``x·Wᵀ + Σ biases`` with the weights held fixed; the output is recorded."""
        bias = sum(b.detach() for b in biases) if biases else None
        y = F.linear(x, weight.detach(), bias)  # type: ignore[arg-type]
        if not y.requires_grad:
            y.requires_grad_()
        self.uses.setdefault(weight, (biases, []))[1].append((x.detach(), y))
        return y

    def gradients(self, loss: torch.Tensor) -> dict[torch.Tensor, torch.Tensor]:
        """Each parameter's gradient ``(workers, *shape)`` of ``loss`` (the sum of the workers'
        losses); a parameter the loss does not reach has none."""
        outputs = [y for _, uses in self.uses.values() for _, y in uses]
        grads = iter(torch.autograd.grad(loss, outputs, allow_unused=True))
        result: dict[torch.Tensor, torch.Tensor] = {}
        blocks = (-1, self.workers, self.rows)
        for weight, (biases, uses) in self.uses.items():
            pairs = [(x, g) for (x, _), g in zip(uses, [next(grads) for _ in uses], strict=True)]
            pairs = [(x, g) for x, g in pairs if g is not None]
            if not pairs:
                continue
            x = torch.cat([x for x, _ in pairs]).view(*blocks, weight.shape[1])
            dy = torch.cat([g for _, g in pairs]).view(*blocks, weight.shape[0])
            # (blocks, workers, rows, ·) → (workers, blocks·rows, ·), then one batched product.
            x = x.transpose(0, 1).flatten(1, 2)
            dy = dy.transpose(0, 1).flatten(1, 2)
            result[weight] = torch.bmm(dy.transpose(1, 2), x)
            for b in biases:
                result[b] = dy.sum(1)
        return result


def _linear(layer: nn.Linear, x: torch.Tensor, tape: Tape | None) -> torch.Tensor:
    if tape is None:
        return F.linear(x, layer.weight, layer.bias)
    return tape.linear(x, layer.weight, (layer.bias,))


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

    def forward(
        self, patches: torch.Tensor, location: torch.Tensor, tape: Tape | None = None
    ) -> torch.Tensor:
        """Features ``(B, 512)``."""
        patch = F.relu(_linear(self.patch, patches, tape))
        both = torch.cat([patch, F.relu(_linear(self.where, location, tape))], dim=1)
        first, second = self.merge[0], self.merge[2]
        assert isinstance(first, nn.Linear) and isinstance(second, nn.Linear)
        return F.relu(_linear(second, F.relu(_linear(first, both, tape)), tape))


class LocationNetwork(nn.Module):
    """A 64-unit layer, then μ by tanh and σ by softplus (plus ``sigma_min``)."""

    def __init__(self, sigma_min: float) -> None:
        super().__init__()
        self.hidden = nn.Linear(LSTM_UNITS[2], LOCATION_UNITS)
        self.mu = nn.Linear(LOCATION_UNITS, 2)
        self.sigma = nn.Linear(LOCATION_UNITS, 2)
        self.sigma_min = sigma_min

    def forward(
        self, h: torch.Tensor, tape: Tape | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and standard deviation ``(B, 2)`` each of the next location."""
        x = F.relu(_linear(self.hidden, F.relu(h), tape))
        mu = torch.tanh(_linear(self.mu, x, tape))
        return mu, F.softplus(_linear(self.sigma, x, tape)) + self.sigma_min


_State = tuple[torch.Tensor, torch.Tensor] | None
"""An LSTM's (h, c), ``None`` when zero."""


def _project(cell: nn.LSTMCell, inputs: torch.Tensor, tape: Tape | None = None) -> torch.Tensor:
    """The input's part of ``cell``'s gates, both biases included."""
    if tape is not None:
        return tape.linear(inputs, cell.weight_ih, (cell.bias_ih, cell.bias_hh))
    return F.linear(inputs, cell.weight_ih, cell.bias_ih + cell.bias_hh)


def _lstm_step(
    cell: nn.LSTMCell, projected: torch.Tensor, state: _State, tape: Tape | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """``cell``'s step (gates i, f, g, o, as :class:`torch.nn.LSTMCell`) from its
    :func:`_project`-ed input; a zero state's products are skipped."""
    gates = projected
    if state is not None:
        hidden = (
            F.linear(state[0], cell.weight_hh)
            if tape is None
            else tape.linear(state[0], cell.weight_hh, ())
        )
        gates = projected + hidden
    i, f, g, o = gates.chunk(4, dim=1)
    c = torch.sigmoid(i) * torch.tanh(g)
    if state is not None:
        c = c + torch.sigmoid(f) * state[1]
    return torch.sigmoid(o) * torch.tanh(c), c


def _lstm_layer(
    cell: nn.LSTMCell, inputs: torch.Tensor, state: _State, steps: int, tape: Tape | None
) -> torch.Tensor:
    """``cell``'s outputs h over ``steps`` glimpses of ``inputs`` (rows glimpse-major)."""
    outputs = []
    for projected in _project(cell, inputs, tape).chunk(steps):
        state = _lstm_step(cell, projected, state, tape)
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
        generator: Generators | None = None,
        locations: torch.Tensor | None = None,
        tape: Tape | None = None,
    ) -> Forward:
        """Glimpses over ``images`` ``(B, 84, 84)``, then the policy over the allowed actions
        ``masks`` ``(B, actions)`` (all of them where none is allowed) and the value. The
        locations are drawn from ``generator`` (one stream, or one per row; the first glimpse
        uniformly) unless ``locations`` ``(B, S, 2)`` gives them; their log-probabilities are
        those of the distribution they are drawn from. A replay at given locations with a
        ``tape`` records its linear maps for per-worker gradients (:class:`Tape`)."""
        if locations is None:
            assert generator is not None and tape is None
            top, locations, log_prob, sigma = self._act(images, generator)
        else:
            top, log_prob, sigma = self._replay(images, locations, tape)
        return Forward(
            _linear(self.policy, top, tape).masked_fill(~allowed(masks), -math.inf),
            _linear(self.value, top, tape).squeeze(1),
            locations,
            log_prob,
            sigma,
        )

    def _starts(self, images: torch.Tensor, tape: Tape | None = None) -> list[_State]:
        """Each LSTM's state before the first glimpse: the context network's output for the
        one it starts, zero (``None``) for the others."""
        states: list[_State] = [None, None, None]
        if self.context is not None:
            small = F.adaptive_avg_pool2d(images[:, None], self.shape.context_size)
            start = F.relu(_linear(self.context, small.flatten(1), tape))
            states[self.shape.context_init - 1] = (start, start)
        return states

    def _act(
        self, images: torch.Tensor, generator: Generators
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """The glimpses one after the other, each location drawn from LSTM 3's state after
        the previous glimpse: LSTM 2's last features (after the ReLU), the locations
        ``(B, S, 2)``, Σ log p and the mean σ."""
        batch, device = images.shape[0], images.device
        states = self._starts(images)
        drawn = [uniform_location(batch, generator, device)]
        log_prob, sigmas = images.new_zeros(batch), []
        for s in range(self.shape.glimpses):
            features = self.glimpse(glimpse(images, drawn[s], self.shape.eta), drawn[s])
            h1, c1 = _lstm_step(self.lstm1, _project(self.lstm1, features), states[0])
            h2, c2 = _lstm_step(self.lstm2, _project(self.lstm2, F.relu(h1)), states[1])
            states[0], states[1] = (h1, c1), (h2, c2)
            if s + 1 == self.shape.glimpses:
                break
            if self.shape.random_locations:
                drawn.append(uniform_location(batch, generator, device))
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
        self, images: torch.Tensor, locations: torch.Tensor, tape: Tape | None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:meth:`_act`'s function at the given locations, computed layer by layer: with every
        location known, the glimpse network, each LSTM's input product and the location
        network run once over all glimpses (rows glimpse-major), and only the recurrent
        products go glimpse by glimpse."""
        batch, glimpses = images.shape[0], self.shape.glimpses
        starts = self._starts(images, tape)
        rows = locations.transpose(0, 1).flatten(0, 1)
        patches = torch.cat(
            [glimpse(images, locations[:, s], self.shape.eta) for s in range(glimpses)]
        )
        features = self.glimpse(patches, rows, tape)
        h1 = _lstm_layer(self.lstm1, features, starts[0], glimpses, tape)
        h2 = F.relu(_lstm_layer(self.lstm2, F.relu(h1), starts[1], glimpses, tape))
        top = h2[-batch:]
        if self.shape.random_locations or glimpses == 1:
            return top, images.new_zeros(batch), images.new_zeros(batch)
        # Glimpse s's LSTM 3 state places glimpse s + 1; the last glimpse places none.
        h3 = _lstm_layer(self.lstm3, h2[:-batch].detach(), starts[2], glimpses - 1, tape)
        mu, sigma = self.location(h3, tape)
        log_prob = location_log_prob(rows[batch:], mu, sigma).sum(1)
        return (
            top,
            log_prob.view(glimpses - 1, batch).sum(0),
            sigma.detach().view(glimpses - 1, batch, 2).mean((0, 2)),
        )


# ---------------------------------------------------------------------------------------------
# Acting


def image_tensor(obs: npt.NDArray[np.float32], device: torch.device | None = None) -> torch.Tensor:
    """Observations ``(84, 84, 1)`` or ``(B, 84, 84, 1)`` → ``(B, 84, 84)`` on ``device``."""
    array = np.ascontiguousarray(np.asarray(obs, dtype=np.float32)[..., 0])
    tensor = torch.from_numpy(array if array.ndim == 3 else array[None])
    return tensor if device is None else tensor.to(device)


def mask_tensor(
    info: dict[str, Any] | Sequence[dict[str, Any]], device: torch.device | None = None
) -> torch.Tensor:
    """``info["action_mask"]`` (of one info or a list of them) → ``(B, actions)``."""
    infos = [info] if isinstance(info, dict) else list(info)
    tensor = torch.from_numpy(np.stack([np.asarray(i["action_mask"], np.bool_) for i in infos]))
    return tensor if device is None else tensor.to(device)


def sample_actions(logits: torch.Tensor, generator: Generators) -> list[int]:
    """One action per row drawn from the softmax of its logits (row i from ``generator[i]``
    when there is one stream per row), on the CPU as :func:`uniform` draws."""
    probs = torch.softmax(logits, dim=1).cpu()
    if isinstance(generator, torch.Generator):
        drawn = torch.multinomial(probs, 1, generator=generator)[:, 0]
    else:
        drawn = torch.cat(
            [torch.multinomial(p, 1, generator=g) for p, g in zip(probs, generator, strict=True)]
        )
    return [int(a) for a in drawn.tolist()]


def sample_action(logits: torch.Tensor, generator: torch.Generator) -> int:
    """An action drawn from the softmax of one row of logits."""
    return sample_actions(logits[:1], [generator])[0]


# ---------------------------------------------------------------------------------------------
# The exported policy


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


#: The card's hyper-parameters that shape no tensor. The export writes them into the weights'
#: metadata too (each as JSON), and both runtimes refuse a card that disagrees: a card edited
#: to another glimpse count would otherwise run a network it does not describe.
UNSHAPED = ("glimpses", "eta", "context_init", "random_locations", "sigma_min")


def export_policy(model: RAA3C, directory: Path) -> None:
    """Writes ``directory/model.safetensors`` (with :data:`UNSHAPED` in its metadata) and
    ``directory/card.json``, each atomically (the tensors on the CPU, wherever the model is)."""
    metadata = {k: json.dumps(getattr(model.shape, k)) for k in UNSHAPED}
    env = make_env()
    write_policy(directory, card(model, env), model, metadata)
    env.close()


def load_policy(directory: Path) -> RAA3C:
    """The network of an exported policy (``directory`` or ``directory/policy``), on the CPU;
    anything else is a :class:`scaffolding.PolicyError`."""
    if (directory / POLICY / "card.json").exists():
        directory = directory / POLICY
    meta, tensors = read_policy(directory, "raa3c")
    _check_unshaped(meta, directory)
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


def _check_unshaped(card: dict[str, Any], directory: Path) -> None:
    """The card against the :data:`UNSHAPED` values in the weights' metadata (a file exported
    before they were written has none, and is taken at the card's word)."""
    from safetensors import safe_open

    with safe_open(directory / "model.safetensors", "pt") as f:
        written = f.metadata() or {}
    for key in (k for k in UNSHAPED if k in written):
        try:
            same = json.loads(written[key]) == card.get(key)
        except ValueError as e:
            raise PolicyError(f"{directory}: the weights' metadata {key} is not JSON: {e}") from e
        if not same:
            raise PolicyError(
                f"{directory}: the card says {key} = {json.dumps(card.get(key))}, but the "
                f"weights were exported with {key} = {written[key]}"
            )
