"""The RAA3C's learning: the experience buffers, the hybrid loss of eq. 5.1 with GAE, each
worker's gradient (alone by autograd, or for many workers in one batched pass), the learning
rate of Alg. 6 and the Adam every worker steps (in shared memory for the asynchronous
workers)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import torch

from scaffolding._native import CheckpointError
from scaffolding.agents.raa3c.network import RAA3C, Forward, Tape

if TYPE_CHECKING:
    from scaffolding.agents.raa3c.training import Args


@dataclass
class Buffer:
    """One worker's experience buffer: up to N_EB transitions of one episode, each with the
    glimpse locations that chose its action."""

    episode: int
    """the worker's episode the transitions belong to (its own count, from 0)"""
    images: list[torch.Tensor] = field(default_factory=list)
    masks: list[torch.Tensor] = field(default_factory=list)
    locations: list[torch.Tensor] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    bootstrap: float = 0.0
    """V̂ of the state after the last transition, 0 after a terminal state"""

    def __len__(self) -> int:
        return len(self.actions)


@dataclass
class Batch:
    """The buffers of W workers padded to ``rows`` transitions, stacked worker-major."""

    images: torch.Tensor
    """(W·rows, 84, 84), zero where padded"""
    masks: torch.Tensor
    """(W·rows, actions), all allowed where padded"""
    locations: torch.Tensor
    """(W·rows, S, 2)"""
    actions: torch.Tensor
    """(W, rows)"""
    rewards: torch.Tensor
    """(W, rows)"""
    valid: torch.Tensor
    """(W, rows): a real transition"""
    bootstrap: torch.Tensor
    """(W,)"""

    @staticmethod
    def of(buffers: Sequence[Buffer], rows: int, device: torch.device) -> Batch:
        """The buffers padded to ``rows`` transitions each (``rows`` ≥ every buffer's
        length)."""
        first = buffers[0]
        image, mask, location = first.images[0], first.masks[0], first.locations[0]
        images, masks, locations = [], [], []
        for b in buffers:
            pad = rows - len(b)
            images += [*b.images, *[torch.zeros_like(image)] * pad]
            masks += [*b.masks, *[torch.ones_like(mask)] * pad]
            locations += [*b.locations, *[torch.zeros_like(location)] * pad]

        def table(values: list[list[Any]], dtype: torch.dtype) -> torch.Tensor:
            padded = [v + [0] * (rows - len(v)) for v in values]
            return torch.tensor(padded, dtype=dtype).to(device)

        return Batch(
            torch.cat(images),
            torch.cat(masks),
            torch.cat(locations),
            table([b.actions for b in buffers], torch.int64),
            table([b.rewards for b in buffers], torch.float32),
            table([[True] * len(b) for b in buffers], torch.bool),
            torch.tensor([b.bootstrap for b in buffers], dtype=torch.float32).to(device),
        )


def advantages_and_returns(
    rewards: torch.Tensor,
    values: torch.Tensor,
    bootstrap: float | torch.Tensor,
    gamma: float,
    lam: float,
    valid: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """GAE advantages A_t and n-step returns R_t of buffers ``(…, n)``, bootstrapped with
    V̂(s_t+n) = ``bootstrap`` ``(…)`` (0 after a terminal state); transitions not ``valid``
    (the padding after a shorter buffer's end) get A = 0 and leave the recursion as it is."""
    n = rewards.shape[-1]
    end = torch.as_tensor(bootstrap, dtype=rewards.dtype, device=rewards.device)
    end = end.expand(rewards.shape[:-1])
    gae, ret, next_value = torch.zeros_like(end), end, end
    advantages, returns = [], []
    for t in reversed(range(n)):
        r, v = rewards[..., t], values[..., t]
        delta = r + gamma * next_value - v
        new_gae, new_ret = delta + gamma * lam * gae, r + gamma * ret
        if valid is not None:
            keep = valid[..., t]
            new_gae = torch.where(keep, new_gae, gae.new_zeros(()))
            new_ret = torch.where(keep, new_ret, ret)
            v = torch.where(keep, v, next_value)
        gae, ret, next_value = new_gae, new_ret, v
        advantages.append(gae)
        returns.append(ret)
    return torch.stack(advantages[::-1], -1), torch.stack(returns[::-1], -1)


@dataclass
class Losses:
    """The parts of eq. 5.1 per buffer ``(W,)`` (summed over its transitions)."""

    policy: torch.Tensor
    location: torch.Tensor
    value: torch.Tensor
    entropy: torch.Tensor
    """mean entropy of the action policy"""

    def total(self, entropy_weight: float) -> torch.Tensor:
        """What each worker minimises ``(W,)``."""
        return self.policy + self.location + self.value - entropy_weight * self.entropy


def hybrid_loss(
    out: Forward,
    actions: torch.Tensor,
    rewards: torch.Tensor,
    bootstrap: float | torch.Tensor,
    args: Args,
    valid: torch.Tensor | None = None,
) -> Losses:
    """Eq. 5.1 on the buffers ``(W, n)`` (or one buffer ``(n,)``) of a replay over their
    ``W·n`` rows: −A·(log π + β·Σ log p(x)) and the squared n-step error, each summed over a
    buffer's ``valid`` transitions."""
    shape = (-1, rewards.shape[-1])
    rewards, actions = rewards.reshape(shape), actions.reshape(shape)
    keep = torch.ones_like(rewards, dtype=torch.bool) if valid is None else valid.reshape(shape)
    value = out.value.view(shape)
    advantages, returns = advantages_and_returns(
        rewards, value.detach(), bootstrap, args.gamma, args.gae_lambda, keep
    )
    log_pi = torch.log_softmax(out.logits, dim=1)
    chosen = log_pi.gather(1, actions.reshape(-1, 1)).view(shape)
    probs = log_pi.exp()
    entropy = -(probs * log_pi.masked_fill(probs == 0, 0.0)).sum(1).view(shape)
    beta = 0.0 if args.random_locations else args.beta
    zero = rewards.new_zeros(())

    def total(x: torch.Tensor) -> torch.Tensor:
        return torch.where(keep, x, zero).sum(1)

    return Losses(
        policy=total(-advantages * chosen),
        location=total(-beta * advantages * out.location_log_prob.view(shape)),
        value=total((returns - value) ** 2),
        entropy=total(entropy) / keep.sum(1),
    )


def buffer_loss(
    model: RAA3C, buffer: Buffer, args: Args, device: torch.device
) -> tuple[Losses, torch.Tensor]:
    """One worker's loss on its buffer, replayed at the stored locations, for autograd; with
    the buffer's mean σ."""
    batch = Batch.of([buffer], len(buffer), device)
    replay = model(batch.images, batch.masks, None, batch.locations)
    losses = hybrid_loss(replay, batch.actions, batch.rewards, batch.bootstrap, args)
    return losses, replay.sigma.mean()


def worker_gradients(
    model: RAA3C, buffers: Sequence[Buffer], args: Args, device: torch.device
) -> tuple[list[dict[torch.Tensor, torch.Tensor]], Losses, torch.Tensor]:
    """Each buffer's own gradient of its loss at ``model``'s parameters, all from one replay
    over the buffers padded to N_EB transitions (each weight read once for every worker) and
    one backward pass (:class:`scaffolding.agents.raa3c.network.Tape`); with the losses
    ``(W,)`` and each buffer's mean σ. A parameter a buffer's loss does not reach has no
    gradient, as with autograd."""
    rows = max(args.buffer, *(len(b) for b in buffers))
    batch = Batch.of(buffers, rows, device)
    tape = Tape(len(buffers), rows)
    replay = model(batch.images, batch.masks, None, batch.locations, tape)
    losses = hybrid_loss(replay, batch.actions, batch.rewards, batch.bootstrap, args, batch.valid)
    grads = tape.gradients(losses.total(args.entropy).sum())
    per_worker = [{p: g[w] for p, g in grads.items()} for w in range(len(buffers))]
    sigma = torch.where(batch.valid, replay.sigma.view(batch.valid.shape), 0.0).sum(1)
    return per_worker, losses, sigma / batch.valid.sum(1)


def learning_rate(args: Args, episodes: int) -> float:
    """α of a worker that has finished ``episodes`` episodes (Alg. 6's α_e):
    max(α_min, α0·δ^⌊e/T⌋)."""
    decays = episodes // args.lr_decay_episodes
    return max(args.lr_min, args.learning_rate * args.lr_decay**decays)


class SharedAdam(torch.optim.Adam):
    """Adam whose whole state — both moment estimates and the step count of every parameter —
    is created at once (in shared memory for CPU tensors), so that every worker's step updates
    one state. The fused implementation updates it in place, as the others do, four times
    faster on the CPU."""

    def __init__(self, params: Any, lr: float) -> None:
        super().__init__(params, lr=lr, fused=True)
        for group in self.param_groups:
            for p in group["params"]:
                state = {
                    "step": torch.zeros((), dtype=torch.float32, device=p.device),
                    "exp_avg": torch.zeros_like(p),
                    "exp_avg_sq": torch.zeros_like(p),
                }
                if p.device.type == "cpu":
                    for tensor in state.values():
                        tensor.share_memory_()  # type: ignore[no-untyped-call, unused-ignore]
                self.state[p] = state

    def restore(self, saved: dict[str, Any]) -> None:
        """Copies a ``state_dict()`` into the state in place."""
        params = [p for group in self.param_groups for p in group["params"]]
        if len(saved["state"]) != len(params):
            raise CheckpointError("the optimiser state has another number of parameters")
        for index, p in enumerate(params):
            for key, tensor in self.state[p].items():
                tensor.copy_(saved["state"][index][key])

    def apply(
        self, model: torch.nn.Module, grads: Sequence[torch.Tensor | None], lr: float
    ) -> None:
        """One step of ``model``'s parameters with ``grads`` (in parameter order, ``None``
        for a parameter without one, which Adam leaves as it is) at learning rate ``lr``."""
        for group in self.param_groups:
            group["lr"] = lr
        for p, g in zip(model.parameters(), grads, strict=True):
            p.grad = g
        self.step()
        for p in model.parameters():
            p.grad = None


def by_order(
    source: torch.nn.Module, grads: dict[torch.nn.Parameter, torch.Tensor]
) -> list[torch.Tensor | None]:
    """``grads`` of ``source``'s parameters (as :func:`worker_gradients` gives them) in
    parameter order, ``None`` where there is none."""
    return [grads.get(p) for p in source.parameters()]
