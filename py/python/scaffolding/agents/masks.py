"""The action masks A(s) (``info["action_mask"]``, ``Batch.action_mask``) as every agent reads
them: in a dead end (no action allowed) every action counts as allowed, so that a choice
always exists. The Rust policy runtime applies the same rule."""

from __future__ import annotations

import math

import torch


def allowed(mask: torch.Tensor) -> torch.Tensor:
    """The masks ``(B, n_actions)`` with every action allowed in the rows that allow none."""
    return mask | ~mask.any(dim=1, keepdim=True)


def masked_argmax(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The greedy actions ``(B,)``: the best allowed action of each row, ties to the lowest
    index; in a dead end the best of all."""
    return q.masked_fill(~allowed(mask), -math.inf).argmax(dim=1)


def masked_max(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """max over the allowed actions of each row ``(B,)`` (over all in a dead end)."""
    return q.masked_fill(~allowed(mask), -math.inf).amax(dim=1)
