"""An exported policy directory (``card.json`` and ``model.safetensors``) for every agent:
written atomically, read as data only, and every way it can be wrong a :class:`PolicyError`
that names the directory."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scaffolding._common import atomic_write
from scaffolding._native import PolicyError

if TYPE_CHECKING:
    import torch

#: The format and version of every exported policy's card.
FORMAT = "scaffolding-policy"
VERSION = 1


def write_policy(
    directory: Path,
    card: dict[str, Any],
    network: torch.nn.Module,
    metadata: dict[str, str] | None = None,
) -> None:
    """Writes ``directory/model.safetensors`` (the network's tensors as float32 on the CPU,
    wherever it runs, with ``metadata`` in the header) and ``directory/card.json``, each
    atomically."""
    import torch
    from safetensors.torch import save

    directory.mkdir(parents=True, exist_ok=True)
    tensors = {
        k: v.detach().to("cpu", torch.float32).contiguous() for k, v in network.state_dict().items()
    }
    with atomic_write(directory / "model.safetensors") as f:
        f.write(save(tensors, metadata=metadata))
    with atomic_write(directory / "card.json", "w") as f:
        f.write(json.dumps(card, indent=1) + "\n")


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
