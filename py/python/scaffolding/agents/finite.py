"""The non-finite check every PyTorch agent applies to what enters learning (observations,
rewards, glance images): a NaN or infinity is reported where it enters, not steps later as a
diverged loss."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import torch

from scaffolding._native import NonFiniteInputError


def check_finite(value: npt.ArrayLike | torch.Tensor, what: str, step: int) -> None:
    """Raises :class:`scaffolding.NonFiniteInputError` naming ``what``, the training
    ``step`` and the first offending entry when ``value`` holds a NaN or infinity."""
    if isinstance(value, torch.Tensor):
        value = value.detach().cpu().numpy()
    array = np.asarray(value)
    if not np.issubdtype(array.dtype, np.inexact):
        return
    bad = ~np.isfinite(array)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise NonFiniteInputError(
            f"at training step {step}: {what} is not finite at index {index} ({array[index]})"
        )
