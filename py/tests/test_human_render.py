"""``render_mode="human"`` opens a pygame window and shows the RGB view in it, tested under a
virtual X server (Xvfb; ``scripts/test`` installs it, and CI may not skip this test)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator

import gymnasium as gym
import pytest

import scaffolding
import scaffolding.vector

# What the child process checks: the window is an X11 window of the view's size, and after
# each step it shows exactly the frame that render_mode="rgb_array" returns.
CHILD = """
import gymnasium as gym, numpy as np, pygame, scaffolding
env = gym.make("scaffolding/SingleObject-v0", render_mode="human")
reference = gym.make("scaffolding/SingleObject-v0", render_mode="rgb_array")
env.reset(seed=4)
reference.reset(seed=4)
assert pygame.display.get_driver() == "x11", pygame.display.get_driver()
assert "window" in pygame.display.get_wm_info()
assert pygame.display.get_caption()[0] == "scaffolding/SingleObject-v0"
for action in (1, 7, 7, 9):
    env.step(action)
    reference.step(action)
    shown = pygame.surfarray.array3d(pygame.display.get_surface()).swapaxes(0, 1)
    assert shown.shape == (scaffolding.RENDER_SIZE, scaffolding.RENDER_SIZE, 3)
    assert np.array_equal(shown, reference.render())
env.close()
assert not pygame.display.get_init()
print("window ok")
"""


@pytest.fixture
def display() -> Iterator[str]:
    """A fresh Xvfb display, e.g. ``":1"``."""
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        if os.environ.get("CI"):
            pytest.fail("Xvfb is missing in CI: scripts/test installs the xvfb package")
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    server = subprocess.Popen(
        [xvfb, "-displayfd", str(write), "-screen", "0", "640x480x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    try:
        assert number, "Xvfb did not report its display"
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_human_render_shows_the_view_in_a_window(display: str) -> None:
    pytest.importorskip("pygame")
    env = {**os.environ, "DISPLAY": display, "SDL_VIDEODRIVER": "x11"}
    done = subprocess.run(
        [sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith("window ok")


def test_render_modes_are_the_metadata() -> None:
    assert gym.make("scaffolding/SingleObject-v0").metadata["render_modes"] == [
        "human",
        "rgb_array",
    ]
    with pytest.raises(scaffolding.InvalidConfigError, match="'human', 'rgb_array'"):
        scaffolding.envs.SingleObjectEnv(render_mode="ansi")
    vector = scaffolding.vector.SingleObjectVectorEnv
    with pytest.raises(scaffolding.InvalidConfigError):
        vector(num_envs=2, render_mode="human")
