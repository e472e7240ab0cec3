"""The DQN's learning step by hand (:mod:`scaffolding.agents.dqn_kernels`) against what it
replaces: its losses' gradients against the hand-computed ones, its backward pass against
autograd's, its direct call of the fused Adam kernel against ``optimizer.step()``, and its
fallback to ``optimizer.step()`` where torch lacks or refuses that call."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

torch = pytest.importorskip("torch")
# The machines that run these tests are small and shared: one thread is faster there.
torch.set_num_threads(1)

from scaffolding.agents import dqn, dqn_kernels  # noqa: E402


def test_the_losses_and_their_gradients_are_the_hand_computed_ones() -> None:
    q = torch.tensor([1.0, 0.0, 3.0, -2.0])
    y = torch.tensor([0.5, 0.0, 0.0, 0.0])  # errors 0.5, 0, 3, -2
    value, grad = dqn_kernels.td_loss(q.clone(), y, "mse")
    assert float(value) == pytest.approx((0.25 + 0 + 9 + 4) / 4)
    assert grad.tolist() == pytest.approx([2 * 0.5 / 4, 0.0, 2 * 3 / 4, 2 * -2 / 4])
    # Huber (β = 1): e²/2 within |e| ≤ 1, |e| − 1/2 beyond; the gradient is e clipped to ±1.
    value, grad = dqn_kernels.td_loss(q.clone(), y, "huber")
    assert float(value) == pytest.approx((0.125 + 0 + 2.5 + 1.5) / 4)
    assert grad.tolist() == pytest.approx([0.5 / 4, 0.0, 1 / 4, -1 / 4])


@pytest.mark.parametrize("loss", ["huber", "mse"])
def test_the_hand_written_gradient_is_autograds(loss: str) -> None:
    """:func:`dqn.learn` backpropagates by hand; its gradient must be the one autograd gives
    for the same loss, dead units, masked and terminal next states included."""
    torch.manual_seed(1)
    network = dqn.QNetwork(11, hidden=(16, 16, 16))
    with torch.no_grad():
        network.hidden[0].bias[:4] = -100.0  # four units that never fire
    target = dqn.QNetwork(11, hidden=(16, 16, 16))
    batch_size = 7
    obs, next_obs = torch.rand(batch_size, 11), torch.rand(batch_size, 11)
    next_mask = torch.rand(batch_size, 11) < 0.5
    next_mask[0] = False  # a dead end
    batch = (
        obs,
        torch.randint(11, (batch_size,)),
        torch.randn(batch_size) * 3,  # errors beyond the Huber loss's quadratic part
        next_obs,
        torch.tensor([True, False, False, True, False, False, False]),
        next_mask,
    )
    reference = dqn.QNetwork(11, hidden=(16, 16, 16))
    reference.load_state_dict(network.state_dict())
    y = dqn.td_target(batch[2], batch[4], target(next_obs).detach(), next_mask, 0.9)
    q = reference(obs).gather(1, batch[1].unsqueeze(1)).squeeze(1)
    functional = torch.nn.functional
    expected_loss = (functional.smooth_l1_loss if loss == "huber" else functional.mse_loss)(q, y)
    expected_loss.backward()  # type: ignore[no-untyped-call, unused-ignore]

    # A plain gradient step of size 1 makes the gradient the parameters' change.
    before = {k: v.clone() for k, v in network.state_dict().items()}
    optimizer = torch.optim.SGD(network.parameters(), lr=1.0)
    value = dqn.learn(network, target, optimizer, batch, 0.9, loss=loss)
    assert torch.allclose(value, expected_loss)
    for name, p in reference.named_parameters():
        assert p.grad is not None
        change = before[name] - network.state_dict()[name]
        assert torch.allclose(change, p.grad, rtol=1e-5, atol=1e-7), name
        assert float(p.grad.abs().sum()) > 0, name


def _never(*args: object) -> None:
    raise AssertionError("called")


class _Torch:
    """torch as :mod:`dqn_kernels` sees it, with ``_fused_adam_`` replaced (``None``: absent,
    as in a torch without it); ``optimizer.step()`` keeps the real one."""

    def __init__(self, kernel: Callable[..., None] | None) -> None:
        self._kernel = kernel

    def __getattr__(self, name: str) -> Any:
        if name != "_fused_adam_":
            return getattr(torch, name)
        if self._kernel is None:
            raise AttributeError(name)
        return self._kernel


Trained = tuple[dqn.QNetwork, torch.optim.Adam]


def _five_steps(after_first: Callable[[torch.optim.Adam], None] = lambda _: None) -> Trained:
    """Five learning steps of a small network with a fused Adam, the same ones at every call;
    ``after_first`` sees the optimiser once its state exists."""
    torch.manual_seed(2)
    network = dqn.QNetwork(11, hidden=(16, 16, 16))
    target = dqn.QNetwork(11, hidden=(16, 16, 16))
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-2, fused=True)
    rng = np.random.default_rng(0)
    buffer = dqn.ReplayBuffer(64, 11, 11)
    for _ in range(64):
        obs = rng.random(11, dtype=np.float32)
        buffer.add(
            obs, int(rng.integers(11)), float(rng.normal()), obs, False, rng.random(11) < 0.5
        )
    for i in range(5):
        dqn.learn(network, target, optimizer, buffer.sample(rng, 8), 0.9)
        if i == 0:
            after_first(optimizer)
    return network, optimizer


def _with_the_optimisers_step(monkeypatch: pytest.MonkeyPatch) -> Trained:
    """:func:`_five_steps` with ``optimizer.step()`` for :func:`dqn_kernels.adam_step`."""
    with monkeypatch.context() as plain:
        plain.setattr(dqn_kernels, "adam_step", lambda optimizer: optimizer.step())
        return _five_steps()


def _assert_same(trained: Trained, reference: Trained) -> None:
    (network, optimizer), (network_ref, optimizer_ref) = trained, reference
    for a, b in zip(network.parameters(), network_ref.parameters(), strict=True):
        assert torch.equal(a, b)
        for key in ("exp_avg", "exp_avg_sq"):
            assert torch.equal(optimizer.state[a][key], optimizer_ref.state[b][key])
        assert float(optimizer.state[a]["step"]) == float(optimizer_ref.state[b]["step"]) == 5.0


def test_the_direct_kernel_call_is_the_optimisers_step(monkeypatch: pytest.MonkeyPatch) -> None:
    """Past the first step (which creates the state) the kernel is called directly; the
    parameters and the optimiser's state stay those of ``optimizer.step()``, step after
    step."""
    reference = _with_the_optimisers_step(monkeypatch)
    direct = _five_steps(lambda optimizer: monkeypatch.setattr(optimizer, "step", _never))
    _assert_same(direct, reference)


@pytest.mark.parametrize("kernel", ["missing", "refusing"])
def test_without_the_kernel_the_step_is_the_optimisers(
    monkeypatch: pytest.MonkeyPatch, kernel: str
) -> None:
    """A torch without ``torch._fused_adam_``, or whose kernel refuses the call (another
    signature), steps by ``optimizer.step()``: the same floats, the step counts undone."""
    reference = _with_the_optimisers_step(monkeypatch)
    refused: list[object] = []

    def refuse(*args: object, **kwargs: object) -> None:
        refused.append(args)
        raise TypeError("_fused_adam_() got an unexpected keyword argument 'beta1'")

    monkeypatch.setattr(dqn_kernels, "torch", _Torch(None if kernel == "missing" else refuse))
    _assert_same(_five_steps(), reference)
    assert len(refused) == (0 if kernel == "missing" else 4)  # every step past the first
