"""The haptic attention model: modules, losses, glance sources, checkpoints, a short run."""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
# The machines that run these tests are small and shared: one thread is faster there.
torch.set_num_threads(1)

import scaffolding  # noqa: E402
from scaffolding import _cli  # noqa: E402
from scaffolding._common import atomic_write  # noqa: E402
from scaffolding.agents import glances, ham  # noqa: E402

ARGS = ham.Args(batch_size=8, glances=3)


def cli(*argv: str) -> dict[str, object]:
    """Runs the CLI in a new process and returns its JSON result."""
    done = subprocess.run(
        [sys.executable, "-m", "scaffolding.agents.ham", "--threads", "1", "--no-progress", *argv],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def test_tactile_network_shapes_and_gradients() -> None:
    net = ham.TactileNetwork(64)
    pressure, location = torch.rand(5, 256), torch.rand(5, 2) * 2 - 1
    out = net(pressure, location)
    assert out.shape == (5, 64)
    out.sum().backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


@pytest.mark.parametrize("core", ["lstm", "mlp"])
def test_memory_shapes_and_gradients(core: str) -> None:
    memory = ham.Memory(core, 64, 256)
    state = memory.initial(4)
    x = torch.randn(4, 64)
    h1, state = memory(x, state)
    h2, state = memory(x, state)
    assert h1.shape == h2.shape == (4, 256)
    assert not torch.equal(h1, h2), "the memory must depend on its state"
    h2.sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in memory.parameters())


def test_location_network_ranges_and_gradients() -> None:
    net = ham.LocationNetwork(256, 64, sigma_min=0.01)
    h = torch.randn(16, 256) * 10
    mu, sigma = net(h)
    assert mu.shape == sigma.shape == (16, 2)
    assert bool((mu.abs() <= 1).all()) and bool((sigma >= 0.01).all() & (sigma <= 1).all())
    (mu.sum() + sigma.sum()).backward()
    grads = [p.grad for p in net.parameters()]
    assert all(g is not None for g in grads)


def test_model_rollout_shapes_and_gradients() -> None:
    torch.manual_seed(0)
    source = glances.SyntheticSource()
    model = ham.HAM(len(source.objects), ARGS)
    assert all(
        float(b.detach().abs().sum()) == 0 for n, b in model.named_parameters() if "bias" in n
    )
    labels = np.arange(8) % 4
    out = ham.rollout(model, source, labels, 3, torch.Generator().manual_seed(0), False)
    assert [t.shape for t in out.logits] == [(8, 4)] * 3
    assert [t.shape for t in out.baselines] == [(8,)] * 3
    assert [t.shape for t in out.log_probs] == [(8,)] * 2
    assert all(bool((loc.abs() <= 1).all()) for loc in out.locations)
    losses = ham.hybrid_loss(out, torch.from_numpy(labels), beta=0.4)
    losses.total().backward()
    for name, p in model.named_parameters():
        assert p.grad is not None and bool(torch.isfinite(p.grad).all()), name
    # Every module learns something: classifier, memory and tactile net from the
    # cross-entropy, the location heads from REINFORCE, the baseline from eq. 6.2.
    for module in ("tactile", "memory", "location", "classifier", "baseline"):
        grad = sum(float(p.grad.abs().sum()) for p in getattr(model, module).parameters())
        assert grad > 0, module


def test_random_locations_leave_the_location_network_untrained() -> None:
    source = glances.SyntheticSource()
    model = ham.HAM(4, ARGS)
    labels = np.arange(8) % 4
    out = ham.rollout(model, source, labels, 3, torch.Generator().manual_seed(0), True)
    assert out.log_probs == []
    ham.hybrid_loss(out, torch.from_numpy(labels), beta=0.4).total().backward()
    assert all(p.grad is None for p in model.location.parameters())


def test_resampling_stays_in_range_without_piling_up_at_the_edge() -> None:
    g = torch.Generator().manual_seed(3)
    mu, sigma = torch.full((20000, 2), 0.9), torch.full((20000, 2), 0.5)
    z = ham.sample_in_range(mu, sigma, g)
    assert bool((z.abs() <= 1).all())
    assert float((z.abs() == 1).float().mean()) < 1e-3
    # Truncation to [-1, 1] pulls the mean of N(0.9, 0.5) below 0.9.
    assert 0.4 < float(z.mean()) < 0.9


def test_reinforce_moves_the_location_mean_toward_rewarded_poses() -> None:
    torch.manual_seed(1)
    net = ham.LocationNetwork(8, 16, sigma_min=0.01)
    h = torch.ones(256, 8)
    optimizer = torch.optim.SGD(net.parameters(), lr=2e-4)
    g = torch.Generator().manual_seed(1)
    labels = torch.zeros(256, dtype=torch.long)
    start = float(net(h)[0][:, 0].mean().detach())
    for _ in range(60):
        mu, sigma = net(h)
        loc = ham.sample_in_range(mu.detach(), sigma.detach(), g)
        log_prob = torch.distributions.Normal(mu, sigma).log_prob(loc).sum(1)
        rewarded = (loc[:, 0] > 0.5).float()
        # The classifier is right exactly at rewarded poses: reward = 1 there, 0 elsewhere.
        logits = torch.stack([2 * rewarded - 1, torch.zeros_like(rewarded)], dim=1)
        # The batch's mean reward as the baseline b.
        out = ham.Rollout([logits], [rewarded.mean().expand(256)], [log_prob])
        losses = ham.hybrid_loss(out, labels, beta=1.0)
        assert torch.equal(losses.reward, rewarded.mean())
        optimizer.zero_grad()
        losses.reinforce.backward()
        optimizer.step()
    end = float(net(h)[0][:, 0].mean().detach())
    assert start < 0.5 < end, (start, end)


def test_learning_rate_follows_tab_b12() -> None:
    assert ham.learning_rate(ARGS, 0) == 8e-4
    assert ham.learning_rate(ARGS, 799) == 8e-4
    assert ham.learning_rate(ARGS, 800) == pytest.approx(8e-4 * 0.97)
    assert ham.learning_rate(ARGS, 10**9) == 1e-6


def test_dataset_lookup_returns_the_nearest_recording_of_the_same_object() -> None:
    rng = np.random.default_rng(0)
    n = 300
    poses = np.stack([rng.uniform(-1, 1, n), rng.uniform(-glances.PHI_MAX, glances.PHI_MAX, n)], 1)
    labels = rng.integers(3, size=n)
    pressure = rng.random((n, 16, 16), dtype=np.float32)
    data = glances.RecordedSource(pressure, poses, labels, ["a", "b", "c"])
    q_labels = rng.integers(3, size=50)
    q_poses = np.stack([rng.uniform(-1, 1, 50), rng.uniform(-1, 1, 50)], 1)
    got = data.glance(q_labels, q_poses)
    for i in range(50):
        mine = np.flatnonzero(labels == q_labels[i])
        d = glances.normalised_pose(poses[mine]) - glances.normalised_pose(q_poses[i])
        best = mine[np.argmin((d**2).sum(1))]
        assert np.array_equal(got[i], pressure[best])


def test_npz_dataset_keeps_its_contact_model(tmp_path: Path) -> None:
    # The live evaluation simulates with the contact model that recorded the dataset.
    arrays = {
        "pressure": np.zeros((2, 16, 16), np.float32),
        "poses": np.zeros((2, 2)),
        "labels": np.array([0, 1]),
        "objects": np.array(["a", "b"]),
    }
    np.savez(tmp_path / "point.npz", model=np.array("point"), **arrays)
    np.savez(tmp_path / "unnamed.npz", **arrays)
    assert glances.RecordedSource.from_npz(tmp_path / "point.npz").model == "point"
    assert glances.RecordedSource.from_npz(tmp_path / "unnamed.npz").model == "patch"


def test_grid_dataset_reproduces_the_source_on_its_grid() -> None:
    toy = glances.SyntheticSource()
    data = toy.grid_dataset(per_axis=11)
    poses = np.array([[0.6, 0.0], [-0.2, glances.PHI_MAX]])
    labels = np.array([2, 0])
    assert np.array_equal(data.glance(labels, poses), toy.glance(labels, poses))
    # A bump is seen only near it: flat and bump-left look alike far to the right.
    far = np.array([[0.7, 0.0], [0.7, 0.0]])
    flat, left = toy.glance(np.array([0, 1]), far)
    assert np.allclose(flat, left, atol=1e-3)
    assert not np.allclose(*toy.glance(np.array([0, 1]), -far), atol=0.1)


def test_bad_batches_are_rejected() -> None:
    data = glances.SyntheticSource().grid_dataset(per_axis=5)
    with pytest.raises(ValueError, match="index 4 objects"):
        data.glance(np.array([4]), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="poses"):
        data.glance(np.array([0, 1]), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        glances.RecordedSource(np.zeros((1, 16, 16)), [[np.nan, 0]], [0], ["a"])


class FakeSimulator:
    """The duck-typed simulator interface: ``objects`` and ``glance(object, x, phi)``."""

    objects = ("groove", "flat")

    def glance(self, object: str, x: float, phi: float) -> tuple[np.ndarray, str]:
        return np.full((16, 16), x + (object == "flat"), dtype=np.float32), "tactile"


def test_live_source_follows_the_given_object_order() -> None:
    live = glances.LiveSource(FakeSimulator(), objects=["flat", "groove"])
    out = live.glance(np.array([0, 1]), np.array([[0.5, 0.0], [0.25, 0.0]]))
    assert out[0, 0, 0] == 1.5 and out[1, 0, 0] == 0.25
    assert live.events == ["tactile", "tactile"]
    with pytest.raises(ValueError, match="no objects"):
        glances.LiveSource(FakeSimulator(), objects=["cube"])


def test_cli_flags_map_to_args(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The logdir's parent must exist before a run starts.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs").mkdir()
    args = ham.parse_args(
        [
            "--glances",
            "2",
            "--random-locations",
            "--core",
            "mlp",
            "--no-progress",
            "--learning-rate",
            "0.01",
            "--logdir",
            "runs/x",
        ]
    )
    assert (args.glances, args.random_locations, args.core, args.progress) == (
        2,
        True,
        "mlp",
        False,
    )
    assert (args.learning_rate, args.logdir) == (0.01, "runs/x")
    for bad in (["--core", "gru"], ["--resume"], ["--glances", "0"]):
        with pytest.raises(SystemExit) as exit:
            _cli.run(ham.main, bad)
        assert exit.value.code == 2, bad
    capsys.readouterr()
    with pytest.raises(SystemExit):
        ham.parse_args(["--help"])
    shown = capsys.readouterr().out
    # Every field is a flag with its docstring's help line and its default.
    fields = dataclasses.fields(ham.Args)
    assert all(re.search(rf"--{f.name.replace('_', '-')}(?![\w-])", shown) for f in fields)
    assert shown.count("(default:") == len(fields)
    assert "seed of every random stream" in shown


def test_resumed_run_is_bitwise_identical(tmp_path: Path) -> None:
    common = [
        "--dataset",
        "synthetic",
        "--glances",
        "2",
        "--batch-size",
        "8",
        "--eval-every",
        "5",
        "--eval-batches",
        "2",
        "--checkpoint-every",
        "10",
    ]
    whole = cli(*common, "--steps", "20", "--logdir", str(tmp_path / "whole"))
    cli(*common, "--steps", "10", "--logdir", str(tmp_path / "split"))
    resumed = cli(*common, "--steps", "20", "--resume", "--logdir", str(tmp_path / "split"))
    a = ham.load_checkpoint(tmp_path / "whole" / ham.CHECKPOINT)
    b = ham.load_checkpoint(tmp_path / "split" / ham.CHECKPOINT)
    assert a["step"] == b["step"] == 20
    for name, tensor in a["model"].items():
        assert tensor.numpy().tobytes() == b["model"][name].numpy().tobytes(), name
    assert a["curve"] == b["curve"] and whole["accuracy"] == resumed["accuracy"]
    saved = json.loads((tmp_path / "split" / ham.RESULT).read_text())
    assert saved == resumed and saved["steps"] == 20 and saved["accuracy_live"] is None


def test_failed_save_leaves_the_previous_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / ham.CHECKPOINT
    ham.save_checkpoint({"step": 1, "w": torch.arange(4)}, path)

    def broken(obj: object, f: object) -> None:
        f.write(b"half a checkpoint")  # type: ignore[attr-defined]
        raise OSError("disk full")

    monkeypatch.setattr(ham.torch, "save", broken)
    with pytest.raises(OSError, match="disk full"):
        ham.save_checkpoint({"step": 2}, path)
    monkeypatch.undo()
    assert ham.load_checkpoint(path)["step"] == 1
    assert os.listdir(tmp_path) == [ham.CHECKPOINT]


def test_atomic_text_write_replaces_the_file_whole(tmp_path: Path) -> None:
    path = tmp_path / ham.RESULT
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(path, "w") as f:
        f.write("half")
        raise RuntimeError
    assert path.read_text() == "old" and os.listdir(tmp_path) == [ham.RESULT]
    with atomic_write(path, "w") as f:
        f.write("new ✓")
    assert path.read_text(encoding="utf-8") == "new ✓" and os.listdir(tmp_path) == [ham.RESULT]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_killed_save_leaves_the_previous_checkpoint(tmp_path: Path) -> None:
    path = tmp_path / ham.CHECKPOINT
    child = textwrap.dedent(f"""
        import sys, torch
        from pathlib import Path
        from scaffolding.agents.ham import save_checkpoint
        path = Path({str(path)!r})
        save_checkpoint({{"step": 1}}, path)
        print("ready", flush=True)
        big = torch.zeros(20_000_000)
        for step in range(2, 10**6):
            save_checkpoint({{"step": step, "w": big}}, path)
    """)
    with subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True) as proc:
        try:
            assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
            time.sleep(0.5)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
    assert ham.load_checkpoint(path)["step"] >= 1


def test_short_training_learns_the_synthetic_objects(tmp_path: Path) -> None:
    args = ham.Args(
        dataset="synthetic",
        glances=2,
        steps=300,
        batch_size=32,
        eval_every=150,
        eval_batches=10,
        live_eval=True,
        live_batches=5,
        progress=False,
        threads=1,
    )
    result = ham.train(args)
    assert result["steps"] == 300 and [p["step"] for p in result["curve"]] == [150, 300]
    # Chance is 0.25; a single random glance cannot separate flat from one-bump objects.
    assert result["accuracy"] > 0.45, result
    assert result["accuracy_live"] is not None and result["accuracy_live"] > 0.4
    assert len(result["accuracy_per_glance"]) == 2


class _FailingSimulator:
    """A live source whose simulator fails in a glance, as a panic inside it reaches Python."""

    objects = glances.SyntheticSource().objects

    def glance(self, labels: np.ndarray, poses: np.ndarray) -> np.ndarray:  # type: ignore[type-arg]
        raise scaffolding.SimulatorError(f"the simulator failed at object {labels[0]}, {poses[0]}")


def test_a_simulator_failure_in_the_live_evaluation_keeps_the_checkpoint(tmp_path: Path) -> None:
    args = ham.Args(
        glances=1, steps=20, batch_size=4, eval_every=10, eval_batches=1, live_eval=True,
        progress=False, threads=1, logdir=str(tmp_path),
    )  # fmt: skip
    with pytest.raises(scaffolding.SimulatorError, match="failed at object"):
        ham.train(args, glances.SyntheticSource(), live=_FailingSimulator)
    assert ham.load_checkpoint(tmp_path / ham.CHECKPOINT)["step"] == 20  # training is kept
    assert not (tmp_path / ham.RESULT).exists()  # no result that claims a live accuracy
    # A ScaffoldingError: the command line prints it as one line naming the glance, exit 2.
    assert issubclass(scaffolding.SimulatorError, scaffolding.ScaffoldingError)


@pytest.mark.parametrize("progress", [True, False])
def test_progress_bar_goes_to_stderr_unless_silenced(
    progress: bool, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ham.Args(glances=1, steps=3, batch_size=4, eval_batches=1, threads=1, progress=progress)
    ham.train(args)
    err = capsys.readouterr().err
    # Standard error is captured, not a terminal: plain progress lines.
    assert "ham: 3/3 (100 %)" in err if progress else err == ""


def test_real_simulator_glances() -> None:
    tactile = (
        importlib.import_module("scaffolding.tactile")
        if importlib.util.find_spec("scaffolding.tactile")
        else None
    )
    if tactile is None or not hasattr(tactile, "Simulator"):
        pytest.skip("scaffolding.tactile has no Simulator")
    sim = tactile.Simulator(seed=0)
    live = glances.LiveSource(sim)
    out = live.glance(np.arange(len(live.objects)), np.zeros((len(live.objects), 2)))
    assert out.shape == (len(live.objects), 16, 16) and out.dtype == np.float32


def test_package_imports_without_torch() -> None:
    code = (
        "import sys; sys.modules['torch'] = None; import scaffolding, scaffolding.agents, "
        "scaffolding.experiments, scaffolding.agents.glances, scaffolding.thesis"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
