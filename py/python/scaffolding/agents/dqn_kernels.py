"""The DQN's learning step without autograd and without ``Optimizer.step``'s overhead, for
speed only: at the network's size and a minibatch of 32, autograd's bookkeeping costs about a
quarter of a step and the optimiser's hooks, profiler scope and grouping of tensors by device
a tenth. The floats are those of ``loss.backward(); optimizer.step()``
(``py/tests/test_dqn_kernels.py`` holds them to it).

:func:`td_step` is the whole step: the loss of the TD errors and its gradient written out
(:func:`td_loss`, :func:`write_gradient`), then :func:`adam_step`, which calls torch's private
fused-Adam kernel directly and falls back to ``optimizer.step()`` where that call is missing
or refused (another torch).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import torch
import torch.nn.functional as F
from torch import nn

if TYPE_CHECKING:
    from scaffolding.agents.dqn import QNetwork

#: Options of a fused Adam that :func:`adam_step`'s direct call does not handle.
_UNHANDLED_ADAM = ("amsgrad", "maximize", "decoupled_weight_decay", "capturable", "differentiable")


def td_step(
    network: QNetwork,
    optimizer: torch.optim.Optimizer,
    obs: torch.Tensor,
    action: torch.Tensor,
    y: torch.Tensor,
    loss: str,
) -> torch.Tensor:
    """One step of ``optimizer`` on the mean loss ``loss`` (see :func:`td_loss`) of the TD
    errors Q(obs, action) − y; returns the loss."""
    with torch.no_grad():
        inputs = network.layer_inputs(obs)
        q = network.head(inputs[-1])
        chosen = action.unsqueeze(1)
        value, grad = td_loss(q.gather(1, chosen).squeeze(1), y, loss)
        grad_q = torch.zeros_like(q).scatter_(1, chosen, grad.unsqueeze(1))
        write_gradient([*network.hidden, network.head], inputs, grad_q)
    adam_step(optimizer)
    return value


def td_loss(q_taken: torch.Tensor, y: torch.Tensor, loss: str) -> tuple[torch.Tensor, torch.Tensor]:
    """The mean loss of the TD errors Q(s, a) − y (``"mse"``: squared; ``"huber"``: smooth
    L1 with β = 1) and its gradient with respect to ``q_taken``."""
    error = q_taken - y
    if loss == "huber":
        return F.smooth_l1_loss(q_taken, y), error.clamp(-1.0, 1.0).div_(len(y))
    return F.mse_loss(q_taken, y), (2.0 * error).div_(len(y))


def write_gradient(
    layers: Sequence[nn.Linear], inputs: Sequence[torch.Tensor], grad_out: torch.Tensor
) -> None:
    """Writes into each parameter's ``.grad`` the gradient of a loss whose gradient with
    respect to the last layer's output is ``grad_out``, for affine ``layers`` with rectified
    outputs between them, ``inputs[i]`` the input of layer ``i`` in the forward pass (its
    first columns the previous layer's rectified output, any further ones joined from
    elsewhere, as the Q-network's one-hot is)."""
    grad = grad_out
    for i in reversed(range(len(layers))):
        layer, x = layers[i], inputs[i]
        if layer.weight.grad is None:
            layer.weight.grad = torch.zeros_like(layer.weight)
            layer.bias.grad = torch.zeros_like(layer.bias)
        torch.mm(grad.t(), x, out=layer.weight.grad)
        torch.sum(grad, dim=0, out=layer.bias.grad)
        if i:
            width = layers[i - 1].out_features
            grad = torch.mm(grad, layer.weight[:, :width]).mul_(x[:, :width] > 0)


def adam_step(optimizer: torch.optim.Optimizer) -> None:
    """``optimizer.step()``. For a fused Adam past its first step (which creates its state),
    the fused kernel is called as ``Optimizer.step`` calls it, on the same tensors: the same
    floats. Without the kernel (``torch._fused_adam_`` missing, or refusing these arguments),
    ``optimizer.step()`` itself."""
    groups = optimizer.param_groups
    group = groups[0]
    kernel = getattr(torch, "_fused_adam_", None)
    if not (
        kernel is not None
        and isinstance(optimizer, torch.optim.Adam)
        and len(groups) == 1
        and group["fused"]
        and not any(group[option] for option in _UNHANDLED_ADAM)
        and optimizer.state
    ):
        optimizer.step()
        return
    params = group["params"]
    states = [optimizer.state[p] for p in params]
    steps = [state["step"] for state in states]
    beta1, beta2 = group["betas"]
    torch._foreach_add_(steps, 1)
    try:
        kernel(
            params,
            [p.grad for p in params],
            [state["exp_avg"] for state in states],
            [state["exp_avg_sq"] for state in states],
            [],
            steps,
            lr=group["lr"],
            beta1=beta1,
            beta2=beta2,
            weight_decay=group["weight_decay"],
            eps=group["eps"],
            amsgrad=False,
            maximize=False,
            grad_scale=None,
            found_inf=None,
        )
    except (TypeError, RuntimeError):  # another signature: it refused before computing
        torch._foreach_sub_(steps, 1)
        optimizer.step()
