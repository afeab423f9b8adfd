"""Drawing SimpleCar with pygame (the pygame-ce distribution), kept apart from the physics.

:class:`Renderer` owns the surface and the single world→pixel transform. pygame is imported
on the first frame only, so the env imports, steps and pickles without it.

Legible at every size: the car is drawn at least :data:`MIN_CAR_RADIUS_FRACTION` of the
frame wide (a 320 px GIF view: a 7 px radius), with a heading tick past its rim, and the
readout sits in a band of its own above the arena (:data:`HUD_BAND_FRACTION` of the frame),
on a backing box, in the largest font that fits the band and the frame's width.

The keyboard map of ``gymnasium.utils.play.play`` (:func:`keys_to_action`) and the ghost car
of ``simplecar play`` (:meth:`Renderer.overlay_ghost`, :meth:`Renderer.status_band`) live
here too: they are pygame's business, not the physics'.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import ACTION_DIM, FORCE, OMEGA, STATE_DIM, THETA, TORQUE, V, X, Y

BACKGROUND = (244, 242, 236)
GRID = (222, 219, 210)
WALL = (60, 60, 60)
GOAL = (46, 160, 67)
CAR = (31, 119, 180)
CAR_EDGE = (16, 62, 96)  # the car's outline and heading tick
HEADING = (255, 255, 255)
HUD_BOX = (255, 255, 255)
HUD_EDGE = (190, 185, 174)
GHOST = (148, 103, 189)  # simplecar play's ghost car, drawn translucent
GHOST_ALPHA = 140  # [0, 255] opacity of the ghost's disk
GHOST_TRAIL_ALPHA = 110  # and of its trail
BAND = (40, 40, 40)  # simplecar play's status band under the view (record's band colours)
BAND_TEXT = (240, 240, 240)
TRAIL = (214, 39, 40)
TEXT = (30, 30, 30)
OBSTACLE = (120, 112, 100)
WAYPOINT_DONE = (170, 200, 170)
RAY = (250, 170, 40)
RGB_MASKS = (0x0000FF, 0x00FF00, 0xFF0000, 0)  # little-endian: bytes in memory are R, G, B

# Drawn size of the disk where the task treats the car as a point (the Obstacles task's
# ``car_radius`` replaces it there) [cm].
CAR_RADIUS_CM = 15.0
# The car is drawn at least this share of the frame's side in radius (320 px: 7 px, 512 px:
# 11 px); the physical 15 cm would be 4 px in compare.gif's 320 px views.
MIN_CAR_RADIUS_FRACTION = 1.0 / 45.0
HUD_BAND_FRACTION = 0.07  # the readout's band above the arena, of the frame's side
HUD_PAD = 3  # [px] between the readout's text and its box
VIEW_MARGIN = 2  # [px] around the position bound, below the band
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


def keys_to_action() -> dict[tuple[int, ...], np.ndarray]:
    """The arrow keys as SimpleCar actions, for ``gymnasium.utils.play.play``: every
    combination of held keys (sorted pygame key codes) → a float32 action in the env's
    normalised Box.

    Up: full force forward (u_f = +1); down: full force backward, a brake while moving
    forward (u_f = -1); left: full torque counterclockwise (u_τ = +1, θ grows: the car turns
    left on the screen, whose y axis points up as the world's); right: clockwise (u_τ = -1).
    Opposite keys cancel. With no key held the action is :func:`noop_action` (zeros), which
    ``play`` takes separately (``noop=``).
    """
    pg = import_pygame()
    effects = {
        pg.K_UP: (FORCE, 1.0),
        pg.K_DOWN: (FORCE, -1.0),
        pg.K_LEFT: (TORQUE, 1.0),
        pg.K_RIGHT: (TORQUE, -1.0),
    }
    mapping: dict[tuple[int, ...], np.ndarray] = {}
    for n in range(1, len(effects) + 1):
        for keys in combinations(sorted(effects), n):
            action = np.zeros(ACTION_DIM, dtype=np.float32)
            for key in keys:
                index, sign = effects[key]
                action[index] += sign
            mapping[keys] = action
    return mapping


def noop_action() -> np.ndarray:
    """The action with no key held: no force, no torque (``play(..., noop=noop_action())``)."""
    return np.zeros(ACTION_DIM, dtype=np.float32)


def _num(value: float, spec: str) -> str:
    """``value`` formatted by ``spec``, with no minus sign on a value that rounds to zero."""
    text = format(value, spec)
    return format(0.0, spec) if float(text) == 0.0 else text


def _readout(size: int, t: float, v: float, omega: float, force: float, torque: float) -> str:
    if size >= 400:
        return (
            f"t {t:5.2f} s   v {_num(v, '7.1f')} cm/s   \u03c9 {_num(omega, '5.2f')} rad/s   "
            f"f {_num(force, '6.1f')}   \u03c4 {_num(torque, '5.1f')}"
        )
    # small frames (GIFs, thumbnails): the same readout without units
    return (
        f"t {t:4.1f}  v {_num(v, '4.0f')}  \u03c9 {_num(omega, '5.2f')}  "
        f"f {_num(force, '4.0f')}  \u03c4 {_num(torque, '4.0f')}"
    )


@lru_cache(maxsize=64)
def _hud_font_size(size: int, band: int) -> int:
    """The largest pygame default-font size whose readout fits a ``band`` px box inside a
    ``size`` px wide frame (a typical widest readout). Cached as a number: a Font object
    would not survive ``pygame.quit()`` (which ``gymnasium.utils.play.play`` calls)."""
    pg = import_pygame()
    pg.font.init()  # idempotent
    widest = _readout(size, 99.95, -999.9, -9.99, -999.9, -99.9)
    for points in range(max(6, 2 * band), 5, -1):
        font = pg.font.Font(None, points)
        width, height = font.size(widest)
        if height <= band - 2 * HUD_PAD and width + 2 * HUD_PAD + 8 <= size:
            return points
    return 6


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
        self.size = size = config.screen_size
        # World→pixel: a band on top for the readout, then the square |x|, |y| <= the
        # position bound (the arena and the one-step overshoot past a wall), centred across.
        self.hud_height = max(10, round(size * HUD_BAND_FRACTION))
        bound = config.position_bound
        self.scale = max(1, size - self.hud_height - 2 * VIEW_MARGIN) / (2.0 * bound)  # [px/cm]
        self._origin = (size / 2.0, self.hud_height + VIEW_MARGIN + bound * self.scale)
        self.min_car_radius = max(3, round(size * MIN_CAR_RADIUS_FRACTION))  # [px]
        self.trail: deque[tuple[int, int]] = deque(maxlen=TRAIL_LENGTH)
        self._pg: Any = None
        self._surface: Any = None
        self._background: Any = None
        self._window: Any = None
        self._clock: Any = None
        self._font: Any = None
        self._layer: Any = None  # the ghost's translucent layer (overlay_ghost)
        shades = np.linspace(1.0, 0.0, TRAIL_SHADES, endpoint=False)[::-1]
        self._trail_colors = [
            tuple(int(b + (t - b) * k) for b, t in zip(BACKGROUND, TRAIL, strict=False))
            for k in shades
        ]

    def to_pixels(self, x: float, y: float) -> tuple[int, int]:
        """World (cm, y up) → pixel (px, y down)."""
        x0, y0 = self._origin
        return int(round(x0 + x * self.scale)), int(round(y0 - y * self.scale))

    def reset(self) -> None:
        self.trail.clear()

    def _setup(self) -> None:
        pg = import_pygame()
        self._pg = pg
        pg.font.init()  # not pg.init(): that also opens audio, which headless boxes lack
        self._font = pg.font.Font(None, _hud_font_size(self.size, self.hud_height))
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

        self._draw_car(surf, cpx, theta, scene.get("car_radius"), CAR, CAR_EDGE, HEADING)
        text = _readout(self.size, t, state[V], state[OMEGA], force, torque)
        self._draw_hud(surf, text)

        if self.render_mode == "human":
            self._window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self._clock.tick(self.fps)
            return None
        return self._frame()

    def car_radii(self, car_radius: float | None = None) -> tuple[int, int]:
        """(disk, ring) radii [px] of the drawn car. Where the task treats the car as a point
        (``car_radius`` None) the disk is :data:`CAR_RADIUS_CM`, at least
        :attr:`min_car_radius`, and there is no ring (0). Where the disk is the car's extent
        (the Obstacles task's ``car_radius``) it is drawn true to scale, and if that is
        smaller than the minimum a ring of the minimum radius marks it."""
        if car_radius is None:
            return max(self.min_car_radius, round(CAR_RADIUS_CM * self.scale)), 0
        disk = max(2, round(float(car_radius) * self.scale))
        return disk, (self.min_car_radius if disk < self.min_car_radius else 0)

    def _draw_car(
        self,
        surf: Any,
        cpx: tuple[int, int],
        theta: float,
        car_radius: float | None,
        fill: Any,
        edge: Any,
        heading: Any,
    ) -> None:
        """The car's disk with an outline, a heading line to its rim and a tick beyond it."""
        pg = self._pg
        disk, ring = self.car_radii(car_radius)
        outer = max(disk, ring)
        pg.draw.circle(surf, fill, cpx, disk)
        pg.draw.circle(surf, edge, cpx, disk, 1)
        if ring:
            pg.draw.circle(surf, fill, cpx, ring, 2)
        c, s = math.cos(theta), math.sin(theta)
        rim = (cpx[0] + disk * c, cpx[1] - disk * s)
        pg.draw.line(surf, heading, cpx, rim, max(2, disk // 4))
        tip = outer + max(3, round(0.6 * outer))  # the tick: past the rim, along the heading
        start = (cpx[0] + outer * c, cpx[1] - outer * s)
        pg.draw.line(surf, edge, start, (cpx[0] + tip * c, cpx[1] - tip * s), 2)

    def _draw_hud(self, surf: Any, text: str) -> None:
        """The readout on a white box, in the band above the arena."""
        pg = self._pg
        label = self._font.render(text, True, TEXT, HUD_BOX)
        height = self.hud_height - 2
        box = pg.Rect(4, 1, label.get_width() + 2 * HUD_PAD, height)
        pg.draw.rect(surf, HUD_BOX, box)
        pg.draw.rect(surf, HUD_EDGE, box, 1)
        surf.blit(label, (box.x + HUD_PAD, box.y + (height - label.get_height()) // 2))

    # -- simplecar play's ghost and status band -------------------------------------------
    def overlay_ghost(
        self, frame: np.ndarray, state: np.ndarray, car_radius: float | None = None
    ) -> np.ndarray:
        """``frame`` (another renderer's of the same config) with a translucent ghost car at
        ``state`` and its own trail (this renderer's, cleared by :meth:`reset`) on top."""
        if self._surface is None:
            self._setup()
        pg = self._pg
        if frame.shape != (self.size, self.size, 3):
            raise ValueError(f"frame must be {(self.size, self.size, 3)}, got {frame.shape}")
        picture = pg.image.frombuffer(np.ascontiguousarray(frame).tobytes(), frame.shape[1::-1],
                                      "RGB")  # fmt: skip
        self._surface.blit(picture, (0, 0))
        if self._layer is None:
            self._layer = pg.Surface((self.size, self.size), pg.SRCALPHA)
        layer = self._layer
        layer.fill((0, 0, 0, 0))
        cpx = self.to_pixels(float(state[X]), float(state[Y]))
        if not self.trail or self.trail[-1] != cpx:
            self.trail.append(cpx)
        if len(self.trail) > 1:
            pg.draw.lines(layer, (*GHOST, GHOST_TRAIL_ALPHA), False, list(self.trail), 2)
        ghost = (*GHOST, GHOST_ALPHA)
        edge = (*(c // 2 for c in GHOST), GHOST_ALPHA)
        self._draw_car(layer, cpx, float(state[THETA]), car_radius, ghost, edge, (*HEADING, 200))
        self._surface.blit(layer, (0, 0))
        return self._frame()

    def status_band(self, lines: Sequence[str]) -> np.ndarray:
        """A band of ``lines`` in the readout's font, light on dark: (H, size, 3) with H =
        len(lines) · :attr:`hud_height`."""
        if self._surface is None:
            self._setup()
        pg = self._pg
        step = self.hud_height
        height = step * len(lines)
        band = pg.Surface((self.size, height), 0, 24, RGB_MASKS)
        band.fill(BAND)
        for k, line in enumerate(lines):
            label = self._font.render(line, True, BAND_TEXT, BAND)
            band.blit(label, (8, k * step + (step - label.get_height()) // 2))
        return np.frombuffer(pg.image.tobytes(band, "RGB"), dtype=np.uint8).reshape(
            height, self.size, 3
        )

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
        self._layer = None
        self._pg = None
