"""Playing an RAA3C policy: the pictures of Fig. 11.2 (the world, the agent image with the
eye's path, the current glimpse) and their video."""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import torch

from scaffolding._common import atomic_write
from scaffolding._native import InvalidConfigError
from scaffolding.agents.raa3c.network import (
    COARSE,
    GLIMPSE,
    IMAGE,
    RAA3C,
    glimpse,
    glimpse_centres,
    image_tensor,
    load_policy,
    make_env,
    mask_tensor,
    sample_action,
)
from scaffolding.agents.raa3c.training import VIDEO_SUFFIXES

if TYPE_CHECKING:
    from scaffolding.agents.raa3c.training import Args


@dataclass
class Frame:
    """What one glimpse shows."""

    world: npt.NDArray[np.uint8]
    """the 300 × 300 × 3 view"""
    image: npt.NDArray[np.float32]
    """the 84 × 84 agent image"""
    centres: list[tuple[float, float]]
    """the glimpse centres so far in this step, (col, row) pixels"""
    patches: npt.NDArray[np.float32]
    """the current glimpse: fine and coarse 10 × 10 patches (2, 10, 10)"""
    caption: str


def play_frames(model: RAA3C, episodes: int, seed: int) -> Iterator[Frame]:
    """One frame per glimpse of ``episodes`` episodes of the policy (drawn actions)."""
    generator = torch.Generator().manual_seed(seed)
    env = make_env(render=True)
    try:
        obs, info = env.reset(seed=seed)
        for episode in range(episodes):
            total, step, terminated, truncated = 0.0, 0, False, False
            while not (terminated or truncated):
                world = np.asarray(env.render(), dtype=np.uint8)
                image = image_tensor(obs)
                with torch.no_grad():
                    out = model(image, mask_tensor(info), generator)
                action = sample_action(out.logits, generator)
                locations = out.locations[0]
                centres = glimpse_centres(locations, model.shape.eta)
                for s in range(len(locations)):
                    patches = glimpse(image, locations[s : s + 1], model.shape.eta)
                    yield Frame(
                        world,
                        image[0].numpy(),
                        [(float(c), float(r)) for c, r in centres[: s + 1]],
                        patches.reshape(2, GLIMPSE, GLIMPSE).numpy(),
                        f"episode {episode + 1}, step {step + 1}, glimpse {s + 1}/"
                        f"{len(locations)}, action {action}, return {total:.1f}",
                    )
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                step += 1
            obs, info = env.reset()
    finally:
        env.close()


def draw_frame(frame: Frame) -> npt.NDArray[np.uint8]:
    """The world, the agent image with the eye's path and the current glimpse boxes, and the
    current glimpse (fine above coarse), side by side with a caption: ``(320, 760, 3)``."""
    from PIL import Image, ImageDraw

    side, scale = 300, 300 / IMAGE
    canvas = Image.new("RGB", (760, 320), "white")
    canvas.paste(Image.fromarray(frame.world), (0, 0))
    gray = Image.fromarray((frame.image * 255).astype(np.uint8)).convert("RGB")
    canvas.paste(gray.resize((side, side), Image.Resampling.NEAREST), (310, 0))
    pen = ImageDraw.Draw(canvas)
    path = [(310 + c * scale, r * scale) for c, r in frame.centres]
    if len(path) > 1:
        pen.line(path, fill=(0, 200, 0), width=2)
    for x, y in path:
        pen.ellipse((x - 3, y - 3, x + 3, y + 3), fill=(0, 200, 0))
    x, y = path[-1]
    for size, colour in ((GLIMPSE, (255, 60, 60)), (GLIMPSE * COARSE, (255, 200, 0))):
        half = size / 2 * scale
        pen.rectangle((x - half, y - half, x + half, y + half), outline=colour, width=2)
    for i, patch in enumerate(frame.patches):
        tile = Image.fromarray((patch * 255).astype(np.uint8)).convert("RGB")
        canvas.paste(tile.resize((140, 140), Image.Resampling.NEAREST), (615, 5 + 150 * i))
    pen.text((5, 303), frame.caption, fill=(0, 0, 0))
    return np.asarray(canvas)


def write_video(pictures: Sequence[npt.NDArray[np.uint8]], video: Path, glimpses: int) -> None:
    """Writes the pictures as a video at 4 frames a second (MP4 by imageio-ffmpeg or GIF by
    Pillow, after ``video``'s suffix) and then the first step's ``glimpses`` pictures side by
    side as a PNG strip beside it (``video`` with the suffix ``.png``), each file atomically."""
    import imageio.v2 as imageio
    from PIL import Image

    if video.suffix not in VIDEO_SUFFIXES:
        raise InvalidConfigError(f"{video}: the video must be one of {', '.join(VIDEO_SUFFIXES)}")
    # The encoders write to a named file: a temporary one beside, renamed when complete.
    tmp = video.with_name(f".{video.stem}.tmp{video.suffix}")
    # 4 frames a second: ffmpeg takes a rate, Pillow a duration per frame (ms).
    timing: dict[str, Any] = (
        {"fps": 4, "macro_block_size": 8}
        if video.suffix == ".mp4"
        else {"duration": 250, "loop": 0}
    )
    try:
        with imageio.get_writer(tmp, **timing) as out:  # type: ignore[arg-type, unused-ignore]
            for picture in pictures:
                out.append_data(picture)  # type: ignore[attr-defined, unused-ignore]
        os.replace(tmp, video)
    finally:
        tmp.unlink(missing_ok=True)
    strip = np.concatenate(list(pictures[:glimpses]), axis=1)
    with atomic_write(video.with_suffix(".png")) as f:
        Image.fromarray(strip).save(f, format="PNG")


def play(args: Args) -> dict[str, Any]:
    """``--play``: runs the policy in ``args.play``; with ``--video`` writes its pictures."""
    assert args.play is not None
    model = load_policy(Path(args.play))
    frames = list(play_frames(model, args.play_episodes, args.seed))
    result: dict[str, Any] = {"frames": len(frames), "glimpses": model.shape.glimpses}
    if args.video is not None:
        video = Path(args.video)
        write_video([draw_frame(f) for f in frames], video, model.shape.glimpses)
        result.update(video=str(video), strip=str(video.with_suffix(".png")))
    return result
