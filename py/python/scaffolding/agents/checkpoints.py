"""Checkpoints of the PyTorch trainers: written atomically, read back whole or refused with a
:class:`scaffolding.CheckpointError` that names the file.

A trainer keeps its whole state (networks, optimiser, every random stream) in one dict of
tensors and plain Python values and saves it with :func:`save_checkpoint`; ``--resume``
reads it with :func:`load_checkpoint`. A run killed at any point, even during a write, leaves
the previous checkpoint whole (:func:`scaffolding._common.atomic_write`). The file is
``MAGIC``, the SHA-256 of the rest, then ``torch.save``'s bytes: torch does not check the
data of the tensors it loads, so without the digest a damaged byte would resume with wrong
weights instead of failing.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Any

import torch

from scaffolding._common import atomic_write
from scaffolding._native import CheckpointError

#: The first bytes of every checkpoint (the format's version is its last byte).
MAGIC = b"SCAFCKP1"
_HEAD = len(MAGIC) + hashlib.sha256().digest_size


def save_checkpoint(state: dict[str, Any], path: Path) -> None:
    """Writes ``state`` through :func:`scaffolding._common.atomic_write`: a crash at any point
    leaves either the old or the new checkpoint, whole."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    payload = buffer.getvalue()
    with atomic_write(path) as f:
        f.write(MAGIC + hashlib.sha256(payload).digest() + payload)


def load_checkpoint(path: Path, keys: tuple[str, ...] = ()) -> dict[str, Any]:
    """Reads a checkpoint written by :func:`save_checkpoint` (tensors and plain Python values
    only: ``weights_only`` loading runs no pickled code). Raises :class:`CheckpointError`
    naming ``path`` when it cannot be read, is damaged, or is not a dict holding every one of
    ``keys``."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise CheckpointError(f"{path}: cannot read the checkpoint ({err})") from err
    payload = data[_HEAD:]
    if data[: len(MAGIC)] != MAGIC or hashlib.sha256(payload).digest() != data[len(MAGIC) : _HEAD]:
        raise CheckpointError(f"{path}: damaged, cut short or not a checkpoint (bad checksum)")
    try:
        # On the CPU: a run on a GPU resumes on a machine without one.
        state: object = torch.load(io.BytesIO(payload), weights_only=True, map_location="cpu")
    except Exception as err:  # torch raises RuntimeError, EOFError or UnpicklingError
        raise CheckpointError(f"{path}: not a readable checkpoint ({err})") from err
    if not isinstance(state, dict):
        raise CheckpointError(f"{path}: not a checkpoint (it holds a {type(state).__name__})")
    missing = [k for k in keys if k not in state]
    if missing:
        raise CheckpointError(f"{path}: not a checkpoint of this trainer (missing {missing})")
    return state
