"""Reading an exported policy directory (``card.json`` and ``model.safetensors``) for every
agent: data only, and every way it can be wrong a :class:`PolicyError` that names the
directory."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scaffolding._native import ScaffoldingError

if TYPE_CHECKING:
    import torch

#: The format and version of every exported policy's card.
FORMAT = "scaffolding-policy"
VERSION = 1


class PolicyError(ScaffoldingError, ValueError):
    """A policy directory that is not one this package exports, or whose weights do not match
    its card; the command lines report it in one line (exit status 2)."""


def read_policy(
    directory: str | os.PathLike[str], architecture: str
) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """The card and the tensors of the ``architecture`` policy in ``directory``."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    path = Path(directory)
    if not path.is_dir():
        raise PolicyError(f"{path}: no such policy directory")
    try:
        card = json.loads((path / "card.json").read_text(encoding="utf-8"))
        tensors = load_file(path / "model.safetensors")
    except (OSError, ValueError, SafetensorError) as e:
        raise PolicyError(f"{path} is not a readable policy directory: {e}") from e
    if not isinstance(card, dict) or (
        card.get("format"),
        card.get("version"),
        card.get("architecture"),
    ) != (FORMAT, VERSION, architecture):
        raise PolicyError(f"{path}: not a {FORMAT} version {VERSION} {architecture} card")
    return card, tensors
