"""``--device auto|cpu|cuda`` of every agent, as Stable-Baselines3's and cleanrl's agents take
it: ``auto`` is the GPU when torch sees one, the CPU otherwise."""

from __future__ import annotations

from typing import Literal

import torch

from scaffolding._native import InvalidConfigError

Device = Literal["auto", "cpu", "cuda"]
"""The choices of ``--device``."""


def resolve(device: Device) -> torch.device:
    """The torch device of ``--device``; ``cuda`` without a GPU is an
    :class:`scaffolding.InvalidConfigError` (reported as one line by the command lines)."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device == "cuda" and not torch.cuda.is_available():
        raise InvalidConfigError(
            "--device cuda: torch sees no CUDA device here (try --device auto)"
        )
    if device not in ("cpu", "cuda"):
        raise InvalidConfigError(f"--device must be auto, cpu or cuda, got {device!r}")
    return torch.device(device)
