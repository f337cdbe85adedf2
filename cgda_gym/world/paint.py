"""Simulated painting: a marker tip colours the canvas tile by tile.

The canvas (``assets/scene.xml``) is a board whose top is covered by square
tiles. A tile is painted once the tip has passed within ``radius`` of its
centre, in the canvas plane, while touching (within ``contact`` of the tile's
top, above or pressed below it). A painted tile takes the paint colour, so the camera sees
the canvas's mean colour move from green towards blue as its painted fraction
grows. The painted state lives in the model's ``geom_rgba`` (it changes no
physics), so each environment must own its model.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["Painter", "CanvasLayout", "PAINT_RGBA"]

#: The paint: blue (hue 232.5 degrees), against the canvas's green (hue 124).
PAINT_RGBA = (0.1, 0.2, 0.9, 1.0)


class Painter:
    """Paints the tiles of ``canvas`` (geoms named ``tile*``) where a tip touches.

    Args:
        model: the MjModel whose tile colours this painter owns.
        canvas: the canvas body's name.
        radius: the marker's painting radius, metres.
        contact: how far above a tile's top the tip still paints, metres.
    """

    def __init__(self, model: mujoco.MjModel, canvas: str = "canvas", radius: float = 0.012,
                 contact: float = 0.006, colour=PAINT_RGBA):
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, canvas)
        if body < 0:
            raise ValueError(f"no canvas body named {canvas!r} in the model")
        self.model = model
        self.body = body
        self.tiles = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] == body
                               and model.geom(g).name.startswith("tile")], dtype=np.int32)
        if not len(self.tiles):
            raise ValueError(f"the canvas {canvas!r} has no geoms named tile*")
        self.radius = radius
        self.contact = contact
        self.colour = np.array(colour, dtype=np.float32)
        self._clean = model.geom_rgba[self.tiles].copy()
        self.painted = np.zeros(len(self.tiles), dtype=bool)

    def reset(self) -> None:
        """Every tile clean again."""
        self.painted[:] = False
        self.model.geom_rgba[self.tiles] = self._clean

    @property
    def fraction(self) -> float:
        """The painted fraction of the canvas's tiles."""
        return float(self.painted.mean())

    def touch(self, data: mujoco.MjData, tip: np.ndarray) -> int:
        """Paint what the tip at world position ``tip`` touches now; returns the
        number of tiles newly painted."""
        rot = data.xmat[self.body].reshape(3, 3)
        centres = (data.geom_xpos[self.tiles] - data.xpos[self.body]) @ rot
        local = (np.asarray(tip, dtype=float) - data.xpos[self.body]) @ rot
        top = centres[:, 2] + self.model.geom_size[self.tiles, 2]
        near = np.hypot(centres[:, 0] - local[0], centres[:, 1] - local[1]) <= self.radius
        touching = (local[2] >= top - self.contact) & (local[2] <= top + self.contact)
        new = near & touching & ~self.painted
        if new.any():
            self.painted |= new
            self.model.geom_rgba[self.tiles[new]] = self.colour
        return int(new.sum())

    def layout(self, data: mujoco.MjData) -> CanvasLayout:
        """Where the tiles are in ``data`` (after ``mj_forward``), in the canvas frame."""
        position = data.xpos[self.body].copy()
        rotation = data.xmat[self.body].reshape(3, 3).copy()
        local = (data.geom_xpos[self.tiles] - position) @ rotation
        return CanvasLayout(position, rotation,
                            top=float(local[0, 2] + self.model.geom_size[self.tiles[0], 2]),
                            rows=np.unique(np.round(local[:, 1], 6)),
                            span=(float(local[:, 0].min()), float(local[:, 0].max())))


@dataclass(frozen=True)
class CanvasLayout:
    """The canvas's pose (world frame) and its tiles in the canvas frame: the
    height of their top, the y of each row, the x span of their centres."""

    position: np.ndarray
    rotation: np.ndarray
    top: float
    rows: np.ndarray
    span: tuple[float, float]
