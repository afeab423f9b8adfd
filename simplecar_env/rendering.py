"""Drawing SimpleCar with pygame (the pygame-ce distribution), kept apart from the physics.

:class:`Renderer` owns the surface and the single world→pixel transform. pygame is imported
on the first frame only, so the env imports, steps and pickles without it.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import OMEGA, STATE_DIM, THETA, V, X, Y

BACKGROUND = (244, 242, 236)
GRID = (222, 219, 210)
WALL = (60, 60, 60)
GOAL = (46, 160, 67)
CAR = (31, 119, 180)
HEADING = (255, 255, 255)
TRAIL = (214, 39, 40)
TEXT = (30, 30, 30)
OBSTACLE = (120, 112, 100)
WAYPOINT_DONE = (170, 200, 170)
RAY = (250, 170, 40)
RGB_MASKS = (0x0000FF, 0x00FF00, 0xFF0000, 0)  # little-endian: bytes in memory are R, G, B

# Drawn size of the disk where the task treats the car as a point (the Obstacles task's
# ``car_radius`` replaces it there) [cm].
CAR_RADIUS_CM = 15.0
TRAIL_LENGTH = 120  # positions kept for the trail [frames]
TRAIL_SHADES = 6  # the trail fades in this many steps towards the background
GRID_SPACING_CM = 100.0


def import_pygame() -> Any:
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "rendering SimpleCar needs pygame; install it with "
            "`pip install 'simplecar[render]'` (which brings pygame-ce)"
        ) from exc
    return pygame


class Renderer:
    """Draws one car, its target and trail, and the task's scene; RGB frames or a window.

    The scene (:attr:`simplecar_env.task.Task.scene`) may hold ``waypoints`` (K, 2) with the
    index ``current`` (drawn numbered, those passed faded), ``obstacles`` (M, 3) of x, y, r
    (rows with r = 0 skipped), ``car_radius`` [cm] and ``rays`` (R, 2), the world points
    where the range readings end.
    """

    def __init__(
        self, config: EnvConfig, render_mode: str, fps: int, title: str = "SimpleCar-v0"
    ) -> None:
        if render_mode not in ("human", "rgb_array"):
            raise ValueError(f"render_mode must be 'human' or 'rgb_array', got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.fps = fps
        self.title = title
        self.size = config.screen_size
        # World→pixel: the view spans the arena, the one-step overshoot past a wall and a
        # band above the top wall for the readout.
        self.half_extent = config.position_bound * 1.07
        self.scale = self.size / (2.0 * self.half_extent)  # [px/cm]
        self.trail: deque[tuple[int, int]] = deque(maxlen=TRAIL_LENGTH)
        self._pg: Any = None
        self._surface: Any = None
        self._background: Any = None
        self._window: Any = None
        self._clock: Any = None
        self._font: Any = None
        shades = np.linspace(1.0, 0.0, TRAIL_SHADES, endpoint=False)[::-1]
        self._trail_colors = [
            tuple(int(b + (t - b) * k) for b, t in zip(BACKGROUND, TRAIL, strict=False))
            for k in shades
        ]

    def to_pixels(self, x: float, y: float) -> tuple[int, int]:
        """World (cm, y up) → pixel (px, y down)."""
        return (
            int(round((x + self.half_extent) * self.scale)),
            int(round((self.half_extent - y) * self.scale)),
        )

    def reset(self) -> None:
        self.trail.clear()

    def _setup(self) -> None:
        pg = import_pygame()
        self._pg = pg
        pg.font.init()  # not pg.init(): that also opens audio, which headless boxes lack
        self._font = pg.font.Font(None, max(11, self.size // 28))
        if self.render_mode == "human":
            pg.display.init()
            pg.display.set_caption(self.title)
            self._window = pg.display.set_mode((self.size, self.size))
            self._clock = pg.time.Clock()
        # 24-bit with R in the lowest byte: the pixel memory is already row-major RGB, so a
        # frame is one memcpy (~30 µs at 512²) instead of image.tobytes' conversion (~400 µs).
        self._surface = pg.Surface((self.size, self.size), 0, 24, RGB_MASKS)
        self._background = self._draw_background()

    def _draw_background(self) -> Any:
        pg = self._pg
        bg = pg.Surface((self.size, self.size), 0, 24, RGB_MASKS)
        bg.fill(BACKGROUND)
        L = self.config.arena_half_size
        n = int(L // GRID_SPACING_CM)
        for k in range(-n, n + 1):
            c = k * GRID_SPACING_CM
            pg.draw.line(bg, GRID, self.to_pixels(c, -L), self.to_pixels(c, L))
            pg.draw.line(bg, GRID, self.to_pixels(-L, c), self.to_pixels(L, c))
        x0, y0 = self.to_pixels(-L, L)
        x1, y1 = self.to_pixels(L, -L)
        pg.draw.rect(bg, WALL, pg.Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1), width=2)
        return bg

    def draw_row(self, task: Any, row: np.ndarray, out: np.ndarray, t: float) -> np.ndarray | None:
        """:meth:`draw` of the car of ``task`` whose row is ``row`` (state, target, task
        columns) and whose last results are ``out`` (the task's output row), at ``t`` [s]."""
        outputs = task.outputs
        force, torque = out[outputs.value("force")], out[outputs.value("torque")]
        goal = row[STATE_DIM : STATE_DIM + 2]  # every task's target columns (task.GX, GY)
        return self.draw(row[:STATE_DIM], goal, t, force, torque, task.scene(row, self.config))

    def draw(
        self,
        state: np.ndarray,
        goal: np.ndarray,
        t: float,
        force: float,
        torque: float,
        scene: dict[str, Any] | None = None,
    ) -> np.ndarray | None:
        """Draw one frame; an (H, W, 3) uint8 array in rgb_array mode, None in human mode."""
        if self._surface is None:
            self._setup()
        pg = self._pg
        surf = self._surface
        surf.blit(self._background, (0, 0))
        scene = scene or {}
        x, y, theta = float(state[X]), float(state[Y]), float(state[THETA])
        cpx = self.to_pixels(x, y)

        for ox, oy, orad in scene.get("obstacles", ()):
            if orad > 0.0:
                opx = self.to_pixels(float(ox), float(oy))
                pg.draw.circle(surf, OBSTACLE, opx, max(2, round(float(orad) * self.scale)))
        for ex, ey in scene.get("rays", ()):
            pg.draw.line(surf, RAY, cpx, self.to_pixels(float(ex), float(ey)), 1)
        goal_px = max(2, round(self.config.goal_radius * self.scale))
        waypoints = scene.get("waypoints")
        if waypoints is not None:
            self._draw_waypoints(surf, waypoints, int(scene.get("current", 0)), goal_px)
        gpx = self.to_pixels(float(goal[0]), float(goal[1]))
        pg.draw.circle(surf, GOAL, gpx, goal_px, 2)
        pg.draw.circle(surf, GOAL, gpx, 3)

        if not self.trail or self.trail[-1] != cpx:
            self.trail.append(cpx)
        self._draw_trail(surf)

        r = max(3, round(float(scene.get("car_radius", CAR_RADIUS_CM)) * self.scale))
        pg.draw.circle(surf, CAR, cpx, r)
        tip = (cpx[0] + r * math.cos(theta), cpx[1] - r * math.sin(theta))
        pg.draw.line(surf, HEADING, cpx, tip, 2)

        if self.size >= 400:
            text = (
                f"t {t:5.2f} s   v {state[V]:7.1f} cm/s   \u03c9 {state[OMEGA]:5.2f} rad/s   "
                f"f {force:6.1f}   \u03c4 {torque:5.1f}"
            )
        else:  # small frames (GIFs, thumbnails): the same readout without units
            text = (
                f"t {t:4.1f}  v {state[V]:4.0f}  \u03c9 {state[OMEGA]:5.2f}  "
                f"f {force:4.0f}  \u03c4 {torque:4.0f}"
            )
        surf.blit(self._font.render(text, True, TEXT, BACKGROUND), (6, 4))

        if self.render_mode == "human":
            self._window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self._clock.tick(self.fps)
            return None
        return self._frame()

    def _draw_waypoints(self, surf: Any, waypoints: Any, current: int, radius: int) -> None:
        """Waypoints numbered from 1, joined in order; those already reached faded."""
        pg = self._pg
        points = [self.to_pixels(float(wx), float(wy)) for wx, wy in waypoints]
        if len(points) > 1:
            pg.draw.lines(surf, GRID, False, points, 1)
        for k, px in enumerate(points):
            color = WAYPOINT_DONE if k < current else GOAL
            pg.draw.circle(surf, color, px, radius, 1 if k != current else 2)
            label = self._font.render(str(k + 1), True, color)
            surf.blit(label, (px[0] + radius // 2 + 2, px[1] - radius - 2))

    def _frame(self) -> np.ndarray:
        """A writable (H, W, 3) uint8 copy of the surface; the buffer view dies here."""
        surf = self._surface
        rows = np.frombuffer(surf.get_buffer(), dtype=np.uint8).reshape(self.size, -1)
        return rows[:, : 3 * self.size].reshape(self.size, self.size, 3).copy()

    def _draw_trail(self, surf: Any) -> None:
        pts = list(self.trail)
        if len(pts) < 2:
            return
        # Oldest stretch in the faintest shade; neighbours share an end point to stay joined.
        bounds = np.linspace(0, len(pts) - 1, TRAIL_SHADES + 1).astype(int)
        for color, lo, hi in zip(self._trail_colors, bounds[:-1], bounds[1:], strict=False):
            if hi > lo:
                self._pg.draw.lines(surf, color, False, pts[lo : hi + 1], 2)

    def close(self) -> None:
        if self._pg is not None and self._window is not None:
            self._pg.display.quit()
        self._window = None
        self._surface = None
        self._background = None
        self._pg = None
