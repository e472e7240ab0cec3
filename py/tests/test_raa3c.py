"""The RAA3C agent (§5.1, §11): glimpses, the location distribution, the hybrid loss, the
batched acting pass and per-worker gradients of the lockstep workers against the unbatched
network, the shared Adam, the spawned workers, reproducible lockstep runs, the device,
checkpoints, the exported policy and the video."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import multiprocessing
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from scaffolding import _cli  # noqa: E402
from scaffolding.agents import raa3c  # noqa: E402

IMAGE = raa3c.IMAGE


def numbered_image() -> Any:
    """An 84 × 84 image whose every pixel is distinct: 1 + row·84 + col."""
    return (torch.arange(IMAGE * IMAGE, dtype=torch.float32) + 1).reshape(1, IMAGE, IMAGE)


def reference_patch(image: np.ndarray[Any, Any], col: float, row: float, size: int) -> Any:
    """The documented patch, cut from the image padded with zeros on every side."""
    pad = 200
    padded = np.pad(image, pad)
    c0, r0 = round(col - size / 2) + pad, round(row - size / 2) + pad
    return padded[r0 : r0 + size, c0 : c0 + size]


@pytest.mark.parametrize(
    ("u", "v", "centre"),
    [
        (0.0, 0.0, (42.0, 42.0)),  # the centre
        (-1.0, 1.0, (0.0, 0.0)),  # the top-left corner (v points up)
        (1.0, -0.5, (84.0, 63.0)),  # the right border
        (3.0, 0.0, (168.0, 42.0)),  # wholly outside: all zero
        (-0.93, -1.4, (2.94, 100.8)),  # partly outside, off the pixel grid
    ],
)
def test_glimpse_pixels(u: float, v: float, centre: tuple[float, float]) -> None:
    image = numbered_image()
    location = torch.tensor([[u, v]])
    col, row = raa3c.glimpse_centres(location, eta=1.0)[0].tolist()
    assert (col, row) == pytest.approx(centre)
    g = raa3c.glimpse(image, location, eta=1.0)
    assert g.shape == (1, 200)
    fine, coarse = g[0, :100].reshape(10, 10), g[0, 100:].reshape(10, 10)
    expected_fine = reference_patch(image[0].numpy(), col, row, 10)
    big = reference_patch(image[0].numpy(), col, row, 20)
    expected_coarse = big.reshape(10, 2, 10, 2).mean(axis=(1, 3))
    np.testing.assert_array_equal(fine.numpy(), expected_fine)
    np.testing.assert_allclose(coarse.numpy(), expected_coarse, rtol=1e-6)
    if u == 0.0 and v == 0.0:  # the centre patch is rows and columns 37..46
        np.testing.assert_array_equal(fine.numpy(), image[0, 37:47, 37:47].numpy())
    if u == 3.0:
        assert not g.any()


def test_eta_shrinks_the_range() -> None:
    col, row = raa3c.glimpse_centres(torch.tensor([[1.0, 1.0]]), eta=0.5)[0].tolist()
    assert (col, row) == pytest.approx((63.0, 21.0))


@pytest.mark.parametrize(("mu", "sigma"), [(0.7, 0.5), (-0.2, 0.15), (0.95, 1.5)])
def test_location_log_prob_is_that_of_the_sampled_distribution(mu: float, sigma: float) -> None:
    m, s = torch.tensor([mu], dtype=torch.float64), torch.tensor([sigma], dtype=torch.float64)
    # A density on [-1, 1]: it integrates to 1 (the truncated normal, not N(μ, σ²)).
    grid = torch.linspace(-1, 1, 20001, dtype=torch.float64)
    density = raa3c.location_log_prob(grid, m.expand_as(grid), s.expand_as(grid)).exp()
    assert float(torch.trapezoid(density, grid)) == pytest.approx(1.0, abs=1e-6)
    # The sampler draws from that density: bin frequencies within 5 standard errors.
    n, bins = 200_000, 20
    generator = torch.Generator().manual_seed(0)
    x = raa3c.sample_location(m.expand(n), s.expand(n), generator)
    assert float(x.min()) >= -1.0 and float(x.max()) <= 1.0
    counts = torch.histc(x, bins=bins, min=-1, max=1)
    edges = torch.linspace(-1, 1, bins + 1, dtype=torch.float64)
    for i in range(bins):
        inside = (grid >= edges[i]) & (grid <= edges[i + 1])
        p = float(torch.trapezoid(density[inside], grid[inside]))
        se = math.sqrt(n * p * (1 - p))
        assert abs(float(counts[i]) - n * p) < 5 * se + 1, (i, float(counts[i]), n * p)


def small_model(**changes: Any) -> Any:
    shape = dict(
        n_actions=10,
        glimpses=3,
        eta=0.8,
        context_size=10,
        context_init=3,
        random_locations=False,
        sigma_min=0.01,
    )
    shape.update(changes)
    torch.manual_seed(0)
    return raa3c.RAA3C(raa3c.Shape(**shape))


def test_replay_at_the_stored_locations_reproduces_the_acting_pass() -> None:
    model = small_model()
    images = torch.rand(4, IMAGE, IMAGE)
    masks = torch.ones(4, 10, dtype=torch.bool)
    masks[:, 3] = False
    with torch.no_grad():
        acted = model(images, masks, torch.Generator().manual_seed(1))
    replay = model(images, masks, torch.Generator().manual_seed(99), acted.locations)
    torch.testing.assert_close(replay.logits, acted.logits)
    torch.testing.assert_close(replay.location_log_prob, acted.location_log_prob)
    assert acted.locations.shape == (4, 3, 2)
    assert torch.isinf(acted.logits[:, 3]).all()  # not allowed
    # The log-probability is that of the truncated normal at the drawn locations.
    assert bool((acted.location_log_prob != 0).all())


def cell_by_cell(model: Any, images: Any, locations: Any) -> tuple[Any, Any]:
    """The network as Fig. 5.1 draws it, glimpse by glimpse through torch's own LSTM cells:
    the action logits (all allowed) and Σ log p of the given locations."""
    batch, glimpses = images.shape[0], locations.shape[1]
    states = [(torch.zeros(batch, n), torch.zeros(batch, n)) for n in raa3c.LSTM_UNITS]
    small = torch.nn.functional.adaptive_avg_pool2d(images[:, None], model.shape.context_size)
    start = torch.relu(model.context(small.flatten(1)))
    states[model.shape.context_init - 1] = (start, start)
    log_prob = torch.zeros(batch)
    for s in range(glimpses):
        x = locations[:, s]
        states[0] = model.lstm1(model.glimpse(raa3c.glimpse(images, x, 0.8), x), states[0])
        states[1] = model.lstm2(torch.relu(states[0][0]), states[1])
        states[2] = model.lstm3(torch.relu(states[1][0]).detach(), states[2])
        if s + 1 < glimpses:
            mu, sigma = model.location(states[2][0])
            log_prob = log_prob + raa3c.location_log_prob(locations[:, s + 1], mu, sigma).sum(1)
    return model.policy(torch.relu(states[1][0])), log_prob


@pytest.mark.parametrize("context_init", [1, 3])
def test_the_layer_by_layer_replay_has_the_cell_by_cell_gradient(context_init: int) -> None:
    model = small_model(context_init=context_init)
    images = torch.rand(5, IMAGE, IMAGE)
    masks = torch.ones(5, 10, dtype=torch.bool)
    locations = torch.rand(5, 3, 2) * 2 - 1
    weights = torch.rand(5, 10)

    def gradients(logits: Any, log_prob: Any) -> list[Any]:
        model.zero_grad(set_to_none=True)
        ((weights * logits.log_softmax(1)).sum() + (log_prob * weights[:, 0]).sum()).backward()
        return [p.grad for p in model.parameters() if p.grad is not None]

    replay = model(images, masks, torch.Generator(), locations)
    ours = gradients(replay.logits, replay.location_log_prob)
    theirs = gradients(*cell_by_cell(model, images, locations))
    assert len(ours) == len(theirs) == len(list(model.parameters())) - 2  # not the value head
    for a, b in zip(ours, theirs, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-6)


def test_only_the_location_loss_reaches_lstm3_and_the_context() -> None:
    model = small_model()
    images = torch.rand(2, IMAGE, IMAGE)
    masks = torch.ones(2, 10, dtype=torch.bool)
    out = model(images, masks, torch.Generator().manual_seed(1))
    (out.logits.log_softmax(1)[:, 0].sum() + out.value.sum()).backward()
    assert model.lstm3.weight_ih.grad is None and model.context.weight.grad is None
    assert model.lstm1.weight_ih.grad is not None
    model.zero_grad(set_to_none=True)
    out = model(images, masks, torch.Generator().manual_seed(1))
    out.location_log_prob.sum().backward()
    assert model.lstm3.weight_ih.grad is not None and model.context.weight.grad is not None
    assert model.lstm2.weight_ih.grad is None and model.glimpse.patch.weight.grad is None


def test_reinforce_moves_the_location_mean_to_the_rewarded_place() -> None:
    """A one-step toy: reward 1 when the second glimpse lands within 0.3 of (0.5, −0.4)."""
    torch.manual_seed(0)
    net = raa3c.LocationNetwork(sigma_min=0.01)
    h = torch.zeros(64, 64)
    target = torch.tensor([0.5, -0.4])
    optimizer = torch.optim.Adam(net.parameters(), lr=3e-3)
    generator = torch.Generator().manual_seed(0)
    args = raa3c.Args(gamma=0.0, gae_lambda=0.0, beta=1.0)
    start = float((net(h)[0][0].detach() - target).norm())
    for _ in range(300):
        mu, sigma = net(h)
        x = raa3c.sample_location(mu.detach(), sigma.detach(), generator)
        rewards = ((x - target).norm(dim=1) < 0.3).float()
        out = raa3c.Forward(
            logits=torch.zeros(64, 10),
            value=torch.full((64,), float(rewards.mean())),
            locations=x[:, None],
            location_log_prob=raa3c.location_log_prob(x, mu, sigma).sum(1),
            sigma=sigma.mean(1),
        )
        losses = raa3c.hybrid_loss(out, torch.zeros(64, dtype=torch.int64), rewards, 0.0, args)
        optimizer.zero_grad()
        losses.location.backward()
        optimizer.step()
    end = float((net(h)[0][0].detach() - target).norm())
    assert end < 0.1 < start


def test_advantages_and_returns() -> None:
    rewards = torch.tensor([0.0, 0.1, 1.0])
    values = torch.tensor([0.5, 0.4, 0.3])
    adv, ret = raa3c.advantages_and_returns(rewards, values, bootstrap=2.0, gamma=0.9, lam=1.0)
    expected_ret = [0.0 + 0.9 * 0.1 + 0.81 * 1.0 + 0.729 * 2.0, 0.1 + 0.9 + 0.81 * 2.0, 2.8]
    torch.testing.assert_close(ret, torch.tensor(expected_ret))
    torch.testing.assert_close(adv, ret - values)  # λ = 1: A = R − V
    adv0, _ = raa3c.advantages_and_returns(rewards, values, bootstrap=2.0, gamma=0.9, lam=0.0)
    torch.testing.assert_close(adv0, torch.tensor([0.0 + 0.36 - 0.5, 0.1 + 0.27 - 0.4, 2.5]))


def test_learning_rate_schedule() -> None:
    args = raa3c.Args()
    assert raa3c.learning_rate(args, 0) == 1e-5
    assert raa3c.learning_rate(args, 9) == pytest.approx(1e-5 * 0.99)
    # A worker's own episodes: 1000 of them leave 1.34·10⁻⁶, 8000 the floor.
    assert raa3c.learning_rate(args, 1000) == pytest.approx(1.34e-6, rel=1e-2)
    assert raa3c.learning_rate(args, 8000) == 1e-8


def test_eleven_evaluation_points_count_each_workers_episodes() -> None:
    assert raa3c.Args().episodes == 8000
    assert raa3c.evaluation_points(raa3c.Args()) == list(range(0, 8001, 800))
    assert raa3c.evaluation_points(raa3c.Args(episodes=3, eval_points=2)) == [0, 3]
    assert raa3c.evaluation_points(raa3c.Args(episodes=5, eval_points=1)) == [5]


def worker_buffers(model: Any, lengths: list[int], seed: int) -> list[Any]:
    """One buffer per worker of the given lengths, acted by ``model`` on random images."""
    generator = torch.Generator().manual_seed(seed)
    buffers = []
    for w, n in enumerate(lengths):
        buffer = raa3c.Buffer(episode=w)
        for t in range(n):
            image = torch.rand(1, IMAGE, IMAGE, generator=generator)
            mask = torch.ones(1, 10, dtype=torch.bool)
            mask[0, (w + t) % 10] = False
            with torch.no_grad():
                out = model(image, mask, generator)
            buffer.images.append(image)
            buffer.masks.append(mask)
            buffer.locations.append(out.locations)
            buffer.actions.append(int(torch.randint(0, 10, (), generator=generator)) or 1)
            buffer.rewards.append(float(t == n - 1) + 0.1 * (t == 0))
        buffer.bootstrap = 0.0 if w == 1 else 0.3 * w
        buffers.append(buffer)
    return buffers


def test_the_batched_acting_pass_is_each_workers_own() -> None:
    model = small_model()
    images = torch.rand(5, IMAGE, IMAGE)
    masks = torch.ones(5, 10, dtype=torch.bool)
    masks[2, :4] = False
    streams = [torch.Generator().manual_seed(10 + w) for w in range(5)]
    alone_streams = [torch.Generator().manual_seed(10 + w) for w in range(5)]
    with torch.no_grad():
        batched = model(images, masks, streams)
        actions = raa3c.sample_actions(batched.logits, streams)
        for w in range(5):
            alone = model(images[w : w + 1], masks[w : w + 1], [alone_streams[w]])
            assert raa3c.sample_actions(alone.logits, [alone_streams[w]]) == [actions[w]]
            torch.testing.assert_close(alone.locations[0], batched.locations[w], atol=1e-5, rtol=0)
            torch.testing.assert_close(alone.value[0], batched.value[w], atol=1e-5, rtol=0)
            torch.testing.assert_close(
                alone.logits.softmax(1)[0], batched.logits.softmax(1)[w], atol=1e-5, rtol=0
            )


@pytest.mark.parametrize(
    "changes", [{}, {"random_locations": True}, {"context_init": 1, "glimpses": 2}]
)
def test_a_batched_per_worker_gradient_is_that_workers_gradient_alone(
    changes: dict[str, Any],
) -> None:
    model = small_model(**changes)
    args = raa3c.Args(
        glimpses=model.shape.glimpses,
        buffer=8,
        entropy=0.01,
        **{k: v for k, v in changes.items() if k == "random_locations"},
    )
    buffers = worker_buffers(model, [8, 3, 5, 1], seed=4)
    cpu = torch.device("cpu")
    grads, losses, _ = raa3c.worker_gradients(model, buffers, args, cpu)
    for w, buffer in enumerate(buffers):
        model.zero_grad(set_to_none=True)
        alone, _ = raa3c.buffer_loss(model, buffer, args, cpu)
        alone.total(args.entropy).sum().backward()
        torch.testing.assert_close(losses.total(args.entropy)[w], alone.total(args.entropy)[0])
        for name, p in model.named_parameters():
            if p.grad is None:  # not reached by this loss (LSTM 3 with random locations)
                assert p not in grads[w], name
            else:
                torch.testing.assert_close(grads[w][p], p.grad, rtol=1e-4, atol=1e-6, msg=name)


def adam_steps(model: Any, optimizer: Any, lock: Any, steps: int) -> None:
    """A worker's updates: ``steps`` Adam steps with gradient 1 on every parameter."""
    for _ in range(steps):
        with lock:
            for p in model.parameters():
                p.grad = torch.ones_like(p)
            optimizer.step()


def test_shared_adam_is_one_state_for_every_worker() -> None:
    context = multiprocessing.get_context("spawn")
    model = torch.nn.Linear(3, 2)
    model.share_memory()
    reference = torch.nn.Linear(3, 2)
    reference.load_state_dict(model.state_dict())
    optimizer = raa3c.SharedAdam(model.parameters(), lr=0.1)
    lock = context.Lock()
    workers = [
        context.Process(target=adam_steps, args=(model, optimizer, lock, 3)) for _ in range(2)
    ]
    for w in workers:
        w.start()
    for w in workers:
        w.join(120)
        assert w.exitcode == 0
    for p in model.parameters():
        state = optimizer.state[p]
        assert float(state["step"]) == 6.0
        assert all(t.is_shared() for t in state.values())
    # The same as six steps of one plain Adam (the gradients are all equal).
    plain = torch.optim.Adam(reference.parameters(), lr=0.1, fused=True)
    for _ in range(6):
        for p in reference.parameters():
            p.grad = torch.ones_like(p)
        plain.step()
    for ours, theirs in zip(model.parameters(), reference.parameters(), strict=True):
        assert torch.equal(ours.detach(), theirs.detach())


def tiny(logdir: Path, **changes: Any) -> Any:
    args = raa3c.Args(
        episodes=3,
        glimpses=2,
        workers=2,
        logdir=str(logdir),
        eval_points=2,
        eval_episodes=1,
        checkpoint_every=1,
        window=2,
        progress=False,
    )
    return dataclasses.replace(args, **changes)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """A run of 2 asynchronous workers, spawned after the native extension's thread pool ran
    here."""
    envs = gym.make_vec(
        "scaffolding/ToolCentered-v0", num_envs=64, vectorization_mode="vector_entry_point"
    )
    envs.reset(seed=0)
    for _ in range(5):
        envs.step(np.zeros(64, dtype=np.int64))
    logdir = tmp_path_factory.mktemp("raa3c")
    result = raa3c.train(tiny(logdir, mode="async"))
    envs.step(np.zeros(64, dtype=np.int64))  # and the pool still works here
    envs.close()
    return logdir, result


def test_two_spawned_workers_complete_after_the_native_pool_ran(
    run_dir: tuple[Path, dict[str, Any]],
) -> None:
    logdir, result = run_dir
    assert result["episodes"] == 3 and result["env_steps"] >= 3 * 2
    assert result["total_episodes"] == 6 and result["mode"] == "async"
    assert [p["episode"] for p in result["curve"]] == [0, 3]
    assert json.loads((logdir / "result.json").read_text()) == result
    for key in ("glimpses", "best_mean_reward", "wall_seconds", "env_steps_per_second"):
        assert key in result
    card = json.loads((logdir / "policy" / "card.json").read_text())
    assert (card["format"], card["version"], card["architecture"]) == (
        "scaffolding-policy",
        1,
        "raa3c",
    )
    assert card["glimpses"] == 2 and card["n_actions"] == 10
    assert card["env"]["arguments"]["frame"] == "target-tool-goal"
    # The exported weights are the master model's, and rebuild the network.
    state = raa3c.load_checkpoint(logdir / "checkpoint.pt")
    policy = raa3c.load_policy(logdir)
    assert set(card["tensors"]) == set(state["model"])
    for name, tensor in policy.state_dict().items():
        assert torch.equal(tensor, state["model"][name]), name
        assert list(tensor.shape) == card["tensors"][name]


def test_resume_restores_the_master_model_and_adam_exactly(
    run_dir: tuple[Path, dict[str, Any]],
) -> None:
    logdir, _ = run_dir
    saved = raa3c.load_checkpoint(logdir / "checkpoint.pt")
    args = tiny(logdir, resume=True, mode="async")
    model = raa3c.RAA3C(raa3c.Shape.of(args, 10))
    model.share_memory()
    optimizer = raa3c.SharedAdam(model.parameters(), args.learning_rate)
    done = raa3c.restore(saved, args, model, optimizer, raa3c.Progress())
    assert done == 3
    for name, tensor in model.state_dict().items():
        assert torch.equal(tensor, saved["model"][name]) and tensor.is_shared(), name
    for index, p in enumerate(model.parameters()):
        for key, tensor in optimizer.state[p].items():
            assert torch.equal(tensor, saved["optimizer"]["state"][index][key])
            assert tensor.is_shared()
    steps = {float(optimizer.state[p]["step"]) for p in model.lstm1.parameters()}
    assert steps == {float(saved["optimizer"]["state"][0]["step"])} and steps != {0.0}
    # Resuming a finished run trains nothing and writes the same model back.
    result = raa3c.train(args)
    assert result["episodes"] == 3 and result["env_steps"] == 0
    again = raa3c.load_checkpoint(logdir / "checkpoint.pt")
    for name, tensor in saved["model"].items():
        assert torch.equal(tensor, again["model"][name]), name
    with pytest.raises(ValueError, match="other arguments"):
        raa3c.restore(saved, tiny(logdir, glimpses=3), model, optimizer, raa3c.Progress())


def short_envs(lockstep: Any, steps: int) -> None:
    """The lockstep workers' environments, with episodes of at most ``steps`` steps."""
    lockstep.close()
    lockstep.envs = [
        gym.make(
            raa3c.ENV_ID,
            frame="target-tool-goal",
            obs="image",
            normalize_image=True,
            goal_reward=1.0,
            contact_reward=True,
            max_steps=steps,
        )
        for _ in lockstep.envs
    ]


DEVICES = ["cpu", *(["cuda"] if torch.cuda.is_available() else [])]


@pytest.mark.parametrize("device", DEVICES)
def test_every_tensor_of_a_lockstep_step_lives_on_the_device(device: str) -> None:
    """Two workers' episodes of 9 steps (an update of 8 transitions and one of 1), every
    tensor an operation reads or makes recorded; the learning rate is each worker's own."""
    from torch.utils._python_dispatch import TorchDispatchMode
    from torch.utils._pytree import tree_leaves

    seen: set[str] = set()

    class Devices(TorchDispatchMode):
        def __torch_dispatch__(
            self, func: Any, types: Any, args: Any = (), kwargs: Any = None
        ) -> Any:
            out = func(*args, **(kwargs or {}))
            for leaf in tree_leaves((args, kwargs, out)):
                if isinstance(leaf, torch.Tensor) and leaf.dim() > 0:
                    seen.add(leaf.device.type)
            return out

    args = raa3c.Args(glimpses=2, workers=2, lr_decay=0.5, lr_decay_episodes=1, progress=False)
    target = torch.device(device)
    torch.manual_seed(0)
    master = raa3c.RAA3C(raa3c.Shape.of(args, 10)).to(target)
    optimizer = raa3c.SharedAdam(master.parameters(), args.learning_rate)
    reports: list[dict[str, Any]] = []
    lockstep = raa3c.Lockstep(args, master, optimizer, target, reports.append)
    short_envs(lockstep, 9)
    before = [p.detach().clone() for p in master.parameters()]
    with Devices():
        lockstep.round(0, 2)
    lockstep.close()
    # Only the random draws and the sampled actions are on the CPU (a row of numbers each,
    # drawn there so that the streams do not depend on the device); everything else is here.
    assert device in seen and (seen == {"cpu"} if device == "cpu" else True)
    assert all(p.device == target for p in master.parameters())
    assert any(not torch.equal(a, p) for a, p in zip(before, master.parameters(), strict=True))
    assert sorted((r["worker"], r["episode"]) for r in reports) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    for r in reports:
        assert r["learning_rate"] == raa3c.learning_rate(args, r["episode"])
        assert r["learning_rate"] == 1e-5 * 0.5 ** r["episode"]


def lockstep_parameters(logdir: Path, **changes: Any) -> dict[str, bytes]:
    raa3c.train(tiny(logdir, **changes))
    state = raa3c.load_checkpoint(logdir / "checkpoint.pt")
    return {k: v.numpy().tobytes() for k, v in state["model"].items()}


def test_a_lockstep_run_is_reproducible_bit_for_bit(tmp_path: Path) -> None:
    changes = dict(episodes=2, glimpses=1, sync_every=1, eval_episodes=1)
    first = lockstep_parameters(tmp_path / "a", **changes)
    assert first == lockstep_parameters(tmp_path / "b", **changes)
    assert first != lockstep_parameters(tmp_path / "c", **changes, seed=2)


@pytest.mark.full
def test_one_lockstep_worker_makes_the_updates_of_one_asynchronous_worker(tmp_path: Path) -> None:
    """With one worker the two modes are the same algorithm (the same snapshot, buffers, draws
    and learning rates); only the replay's arithmetic differs (the tape against autograd), so
    the parameters' changes agree to rounding (1.6·10⁻⁷ relative when this was written), not
    to the bit."""
    changes = dict(episodes=2, glimpses=2, workers=1, sync_every=1, eval_episodes=1)
    deltas = []
    for mode in ("lockstep", "async"):
        args = tiny(tmp_path / mode, mode=mode, **changes)
        raa3c.train(args)
        torch.manual_seed(args.seed)
        start = raa3c.RAA3C(raa3c.Shape.of(args, 10)).state_dict()
        trained = raa3c.load_checkpoint(tmp_path / mode / "checkpoint.pt")["model"]
        deltas.append(torch.cat([(trained[k] - start[k]).flatten() for k in start]))
    lockstep, asynchronous = deltas
    assert float(asynchronous.norm()) > 0
    assert float((lockstep - asynchronous).norm() / asynchronous.norm()) < 1e-4


@pytest.mark.full
def test_eight_lockstep_workers_are_reproducible_and_resume_after_a_kill(tmp_path: Path) -> None:
    """Eight workers, twice the same to the bit, and killed and resumed like one never killed
    (the fault injection of ``faults.py``)."""
    from faults import Trainer, assert_resumes_like_an_uninterrupted_run

    changes = dict(episodes=2, glimpses=2, workers=8, sync_every=1, eval_episodes=1)
    first = lockstep_parameters(tmp_path / "a", **changes)
    assert first == lockstep_parameters(tmp_path / "b", **changes)
    trainer = Trainer(
        "scaffolding.agents.raa3c",
        (
            *("--glimpses", "2", "--workers", "8", "--sync-every", "1"),
            *("--eval-points", "2", "--eval-episodes", "1", "--checkpoint-every", "1"),
            "--no-progress",
        ),
        length=("--episodes", "6"),
        short="1",
    )
    assert_resumes_like_an_uninterrupted_run(trainer, tmp_path / "killed", seed=37)


def test_a_damaged_policy_is_a_policy_error(tmp_path: Path) -> None:
    from scaffolding import PolicyError

    raa3c.export_policy(small_model(glimpses=2), tmp_path / "policy")
    card = tmp_path / "policy" / "card.json"
    meta = json.loads(card.read_text())
    card.write_text(json.dumps({**meta, "n_actions": meta["n_actions"] + 2}))
    with pytest.raises(PolicyError, match="do not match the card"):
        raa3c.load_policy(tmp_path)
    weights = tmp_path / "policy" / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:500])
    with pytest.raises(PolicyError, match="not a readable policy"):
        raa3c.load_policy(tmp_path)


def test_a_card_with_another_glimpse_count_than_its_weights_is_a_policy_error(
    tmp_path: Path,
) -> None:
    from scaffolding import PolicyError

    raa3c.export_policy(small_model(glimpses=2), tmp_path / "policy")
    card = tmp_path / "policy" / "card.json"
    meta = json.loads(card.read_text())
    assert raa3c.load_policy(tmp_path).shape.glimpses == 2
    card.write_text(json.dumps({**meta, "glimpses": 3}))  # no tensor's shape depends on it
    with pytest.raises(PolicyError, match="card says glimpses = 3, but the weights were exported"):
        raa3c.load_policy(tmp_path)


def test_video_and_strip(tmp_path: Path) -> None:
    imageio = pytest.importorskip("imageio.v2")
    raa3c.export_policy(small_model(glimpses=2), tmp_path / "policy")
    model = raa3c.load_policy(tmp_path)
    assert torch.equal(model.lstm1.weight_ih, small_model(glimpses=2).lstm1.weight_ih)
    frames = list(itertools.islice(raa3c.play_frames(model, episodes=1, seed=3), 4))
    assert [len(f.centres) for f in frames] == [1, 2, 1, 2]  # the eye's path within a step
    pictures = [raa3c.draw_frame(f) for f in frames]
    assert pictures[0].shape == (320, 760, 3) and pictures[0].dtype == np.uint8
    for suffix in (".mp4", ".gif"):
        video = tmp_path / f"out{suffix}"
        raa3c.write_video(pictures, video, glimpses=2)
        if suffix == ".mp4":
            import imageio_ffmpeg

            assert imageio_ffmpeg.count_frames_and_secs(str(video))[0] == 4
        else:
            assert len(imageio.mimread(video)) == 4
        strip = imageio.imread(video.with_suffix(".png"))
        assert strip.shape == (320, 2 * 760, 3)


def test_bad_arguments_exit_with_status_2(tmp_path: Path) -> None:
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "result.json").write_text("{}")
    (tmp_path / "old.mp4").write_text("an earlier video")
    (tmp_path / "strip.png").write_text("an earlier strip")
    for argv in (
        ["--glimpses", "0"],
        ["--eta", "1.5"],
        ["--mode", "async", "--device", "cuda"],  # asynchronous workers are CPU processes
        ["--mode", "both"],
        ["--video", "x.mp4"],
        ["--play", str(tmp_path / "missing")],
        ["--logdir", str(tmp_path / "run")],  # holds a result: --resume or --force
        ["--logdir", str(tmp_path / "run" / "result.json" / "x")],  # under a file
        # The video's name, directory and an earlier video are checked before any playback.
        ["--play", str(tmp_path / "run"), "--video", str(tmp_path / "x.avi")],
        ["--play", str(tmp_path / "run"), "--video", str(tmp_path / "no" / "x.mp4")],
        ["--play", str(tmp_path / "run"), "--video", str(tmp_path / "old.mp4")],
        ["--play", str(tmp_path / "run"), "--video", str(tmp_path / "strip.gif")],
    ):
        with pytest.raises(SystemExit) as e:
            _cli.run(raa3c.main, argv)
        assert e.value.code == 2, argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.mp4", "run", "strip.png"]
    assert (tmp_path / "old.mp4").read_text() == "an earlier video"


@pytest.mark.parametrize(
    ("module", "cells"),
    [("table_11_1", 8), ("fig_11_5", 4), ("fig_11_6", 3)],
)
def test_tables_run_their_cells_through_the_executor(
    module: str, cells: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The commands' plumbing, with a stand-in for training (the agent is tested above)."""
    import importlib

    from scaffolding import plots

    planned: list[Any] = []

    def fake_train(args: Any) -> dict[str, Any]:
        planned.append(args)
        best = 0.1 * args.glimpses + (0.0 if args.random_locations else 0.05) + 0.01 * args.seed
        curve = [{"episode": e, "mean_reward": best * e / 4} for e in (0, 2, 4)]
        return {
            "best_mean_reward": best,
            "best_episode": 4,
            "curve": curve,
            "env_steps_per_second": 1.0,
            "wall_seconds": 0.0,
        }

    monkeypatch.setattr(raa3c, "train", fake_train)
    main = importlib.import_module(f"scaffolding.experiments.raa3c.{module}").main
    main(["--repeats", "2", "--episodes", "4", "--out", str(tmp_path), "--no-progress"])
    assert len(planned) == 2 * cells
    assert {a.seed for a in planned} == {1, 2} and {a.episodes for a in planned} == {4}
    table = (tmp_path / "table.md").read_text()
    results = json.loads((tmp_path / "results.json").read_text())
    assert len(results["runs"]) == cells and all(len(r) == 2 for r in results["runs"].values())
    if module == "table_11_1":
        assert "| 6 | 0.665 ± 0.005 (0.66–0.67) | 0.788 ± 0.063 |" in table
        assert {(a.glimpses, a.random_locations) for a in planned} == {
            (g, r) for g in (3, 6, 8, 10) for r in (False, True)
        }
    else:
        assert {a.glimpses for a in planned} == {6}
    figure = plots.figure_from(results)
    assert sum(len(p.curves) for p in figure.rows[0]) >= cells
    if importlib.util.find_spec("matplotlib") is not None:
        assert (tmp_path / "curves.png").stat().st_size > 0
