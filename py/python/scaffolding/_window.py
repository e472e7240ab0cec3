"""The window of ``render_mode="human"``: RGB frames shown with pygame at a fixed frame rate,
as Gymnasium's Box2D environments show theirs."""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled


class Window:
    """A ``size`` × ``size`` pygame window that shows one RGB frame per :meth:`show`, at most
    ``fps`` frames per second."""

    def __init__(self, size: int, fps: int, title: str) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        if sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        ):
            # No display to show a window on (a server, CI; Gymnasium's check_env probes
            # "human" there too): SDL's dummy driver, instead of its probing noise.
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        try:
            import pygame
        except ImportError as e:
            raise DependencyNotInstalled(
                'render_mode="human" needs pygame (a dependency of scaffolding): pip install pygame'
            ) from e
        self._pygame: Any = pygame
        pygame.display.init()
        pygame.display.set_caption(title)
        self._screen = pygame.display.set_mode((size, size))
        self._clock = pygame.time.Clock()
        self._fps = fps

    def show(self, frame: np.ndarray[Any, np.dtype[np.uint8]]) -> None:
        """Draws ``frame`` (rows × columns × RGB) and waits for the frame rate."""
        pygame = self._pygame
        # pygame's surfaces are indexed (x, y): columns first.
        surface = pygame.surfarray.make_surface(np.ascontiguousarray(frame.swapaxes(0, 1)))
        self._screen.blit(surface, (0, 0))
        pygame.event.pump()
        self._clock.tick(self._fps)
        pygame.display.flip()

    def close(self) -> None:
        """Closes the window."""
        self._pygame.display.quit()
