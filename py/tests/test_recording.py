"""MCAP glance datasets: our files open with the plain ``mcap`` package, files it writes by our
documented schema open as :class:`scaffolding.tactile.GlanceFile`, and damaged files raise the
documented exceptions (never anything else)."""

from __future__ import annotations

import base64
import json
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

import scaffolding
from scaffolding import tactile

N = 12


def arrays() -> dict[str, object]:
    rng = np.random.default_rng(3)
    return {
        "objects": [["edge", "flat", "ridge"][i % 3] for i in range(N)],
        "poses": np.stack([np.linspace(-1, 1, N), np.linspace(-0.9, 0.9, N)], axis=1),
        "events": ["tactile" if i % 4 else "no-contact" for i in range(N)],
        "depths": rng.uniform(0, 2, N),
        "pressure": rng.uniform(0, 1, (N, 16, 16)),
    }


@pytest.fixture(scope="module")
def glance_file(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    path = tmp_path_factory.mktemp("mcap") / "glances.mcap"
    assert tactile.write_glances(path, seed=9, **arrays()) == 2 * N
    return path


def test_dataset_reads_back_what_was_written(glance_file: pathlib.Path) -> None:
    data = tactile.GlanceFile(glance_file)
    a = arrays()
    assert len(data) == N
    assert data.pressure.dtype == np.float32 and data.pressure.shape == (N, 16, 16)
    np.testing.assert_array_equal(data.pressure, np.float32(a["pressure"]))
    np.testing.assert_array_equal(data.poses, np.float32(a["poses"]))
    np.testing.assert_array_equal(data.depths, np.float32(a["depths"]))
    assert data.object_names == a["objects"] and data.events == a["events"]
    assert data.objects == ["edge", "flat", "ridge"]
    assert data.labels.tolist() == [i % 3 for i in range(N)]
    assert data.metadata["seed"] == "9" and data.damage is None
    assert data.schemas == ["foxglove.RawImage", "scaffolding.Glance"]


def test_export_to_npz(glance_file: pathlib.Path, tmp_path: pathlib.Path) -> None:
    data = tactile.GlanceFile(glance_file)
    data.save_npz(tmp_path / "glances.npz")
    with np.load(tmp_path / "glances.npz") as npz:
        np.testing.assert_array_equal(npz["pressure"], data.pressure)
        assert npz["objects"].tolist() == data.objects
        assert npz["events"].tolist() == data.events
        np.testing.assert_array_equal(npz["labels"], data.labels)


def test_our_file_opens_with_the_plain_mcap_package(glance_file: pathlib.Path) -> None:
    with open(glance_file, "rb") as f:
        reader = make_reader(f)
        messages = list(reader.iter_messages())
        summary = reader.get_summary()
    assert summary is not None
    assert {s.name for s in summary.schemas.values()} == {
        "foxglove.RawImage",
        "scaffolding.Glance",
    }
    images = [json.loads(m.data) for _, c, m in messages if c.topic == "/tactile/pressure"]
    glances = [json.loads(m.data) for _, c, m in messages if c.topic == "/tactile/glance"]
    assert len(images) == len(glances) == N
    a = arrays()
    for i, (image, glance) in enumerate(zip(images, glances, strict=True)):
        assert (image["encoding"], image["width"], image["height"]) == ("32FC1", 16, 16)
        pressure = np.frombuffer(base64.b64decode(image["data"]), dtype="<f4").reshape(16, 16)
        np.testing.assert_array_equal(pressure, np.float32(a["pressure"][i]))
        assert glance["object"] == a["objects"][i]
        assert glance["index"] == i


def write_with_plain_mcap(path: pathlib.Path, compression: CompressionType) -> None:
    """A glance file by the schema of docs/recording.md, written without our code."""
    a = arrays()
    with open(path, "wb") as f:
        writer = Writer(f, compression=compression)
        writer.start(profile="", library="test")
        image_schema = writer.register_schema(
            name="foxglove.RawImage", encoding="jsonschema", data=b'{"type": "object"}'
        )
        glance_schema = writer.register_schema(
            name="scaffolding.Glance", encoding="jsonschema", data=b'{"type": "object"}'
        )
        images = writer.register_channel("/tactile/pressure", "json", image_schema)
        glances = writer.register_channel("/tactile/glance", "json", glance_schema)
        for i in range(N):
            t = i * 100_000_000
            pressure = np.float32(a["pressure"][i]).astype("<f4").tobytes()
            image = {
                "timestamp": {"sec": t // 10**9, "nsec": t % 10**9},
                "frame_id": "tactile_array",
                "width": 16,
                "height": 16,
                "encoding": "32FC1",
                "step": 64,
                "data": base64.b64encode(pressure).decode(),
            }
            glance = {
                "index": i,
                "object": a["objects"][i],
                "x": float(a["poses"][i][0]),
                "phi": float(a["poses"][i][1]),
                "event": a["events"][i],
                "depth": float(a["depths"][i]),
            }
            for channel, message in ((images, image), (glances, glance)):
                writer.add_message(
                    channel,
                    log_time=t,
                    publish_time=t,
                    sequence=i,
                    data=json.dumps(message).encode(),
                )
        writer.finish()


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.NONE])
def test_a_file_of_the_plain_mcap_package_opens_as_a_dataset(
    tmp_path: pathlib.Path, compression: CompressionType
) -> None:
    path = tmp_path / "plain.mcap"
    write_with_plain_mcap(path, compression)
    data = tactile.GlanceFile(path)
    np.testing.assert_array_equal(data.pressure, np.float32(arrays()["pressure"]))
    np.testing.assert_array_equal(data.poses, np.float32(arrays()["poses"]))
    assert data.object_names == arrays()["objects"]


def test_truncated_files_raise_and_recover(
    glance_file: pathlib.Path, tmp_path: pathlib.Path
) -> None:
    data = glance_file.read_bytes()
    path = tmp_path / "cut.mcap"
    for cut in range(0, len(data), max(1, len(data) // 200)):
        path.write_bytes(data[:cut])
        with pytest.raises(scaffolding.TruncatedRecordingError):
            tactile.GlanceFile(path)
        recovered = tactile.GlanceFile(path, recover=True)
        assert recovered.damage is not None
        np.testing.assert_array_equal(
            recovered.pressure, np.float32(arrays()["pressure"])[: len(recovered)]
        )


def test_corrupt_and_missing_files_raise(glance_file: pathlib.Path, tmp_path: pathlib.Path) -> None:
    data = bytearray(glance_file.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path = tmp_path / "flipped.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(scaffolding.CorruptRecordingError):
        tactile.GlanceFile(path)
    with pytest.raises(scaffolding.RecordingFileError):
        tactile.GlanceFile(tmp_path / "missing.mcap")
    assert issubclass(scaffolding.CorruptRecordingError, ValueError)
    assert issubclass(scaffolding.RecordingFileError, OSError)


def test_mismatched_arrays_raise(tmp_path: pathlib.Path) -> None:
    a = arrays()
    a["pressure"] = np.zeros((N, 8, 8))
    with pytest.raises(scaffolding.InvalidDataError):
        tactile.write_glances(tmp_path / "bad.mcap", **a)
    a = arrays()
    a["depths"] = np.full(N, np.nan)
    with pytest.raises(scaffolding.RecordingSchemaError):
        tactile.write_glances(tmp_path / "nan.mcap", **a)


@settings(max_examples=200, deadline=None)
@given(
    flips=st.lists(
        st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=4
    ),
    keep=st.floats(0.5, 1),
)
def test_random_damage_raises_a_recording_error(
    glance_file: pathlib.Path,
    tmp_path_factory: pytest.TempPathFactory,
    flips: list[tuple[float, int]],
    keep: float,
) -> None:
    data = bytearray(glance_file.read_bytes())
    for at, mask in flips:
        data[int(at * len(data))] ^= mask
    data = data[: max(1, int(keep * len(data)))]
    if bytes(data) == glance_file.read_bytes():
        return
    path = tmp_path_factory.mktemp("damage") / "damaged.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(scaffolding.RecordingError):
        tactile.GlanceFile(path)
    tactile.GlanceFile(path, recover=True)
