"""Simulated spray painting of the tracked object's tiles.

The object (``assets/scene.xml``) carries thin paint tiles (geoms named
``paint*``) over the faces the Kinect sees. A spray nozzle (the robot's is the
``nozzle`` site on the back of its hand, spraying along the site's z axis)
deposits paint on every tile its cone reaches, and a tile's colour blends from
clean towards the paint's as its paint builds up, so the camera sees the
object's mean colour move from green towards blue. The deposit rate on a tile
at distance r, at angle theta off the nozzle's axis, whose face turns cos(phi)
towards the nozzle, is

    rate * cos(phi) / r^2 * exp(-(theta / spread)^2)     (theta < cone, r < reach)

per second: a spot that widens with distance and fades with it, so every pose
that points the nozzle roughly at the object paints some of it (the search
has a slope, not a plateau). A tile hidden from the nozzle (a ray from the
nozzle to the tile's centre hits something else first) gets nothing. The
coverage c of a tile, deposit d, is 1 - exp(-d); its colour is the clean
colour blended with the paint's by c.

The painted state lives in the model's ``geom_rgba`` (it changes no physics),
so each environment must own its model.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..errors import UserError

__all__ = ["Painter", "PAINT_RGBA", "SprayNozzle"]

#: The paint: blue (hue 232.5 degrees), against the object's green (hue 124).
PAINT_RGBA = (0.1, 0.2, 0.9, 1.0)


class SprayNozzle:
    """The spray's shape.

    Attributes:
        rate: deposit per second on a tile facing the nozzle 1 m away on its axis.
        cone: half-angle beyond which nothing lands, degrees.
        spread: the spot's angular width (the 1/e angle), degrees.
        reach: distance beyond which nothing lands, metres.
    """

    def __init__(self, rate: float = 0.05, cone: float = 40.0, spread: float = 15.0, reach: float = 0.6):
        for name, value in (("rate", rate), ("cone", cone), ("spread", spread), ("reach", reach)):
            if not (math.isfinite(value) and value > 0):
                raise UserError(f"SprayNozzle.{name} must be a positive number, got {value!r}")
        self.rate, self.reach = float(rate), float(reach)
        self.cos_cone = math.cos(math.radians(cone))
        self.spread = math.radians(spread)


class Painter:
    """Paints the tiles of ``body`` (geoms named ``paint*``) where a nozzle sprays.

    Args:
        model: the MjModel whose tile colours this painter owns.
        body: the painted body's name.
        nozzle: the spray's shape (:class:`SprayNozzle`).
        colour: the paint's rgba.
    """

    def __init__(self, model: mujoco.MjModel, body: str = "object", nozzle: SprayNozzle | None = None,
                 colour=PAINT_RGBA):
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if body_id < 0:
            raise UserError(f"no body named {body!r} in the model")
        self.model = model
        self.body = body_id
        self.tiles = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] == body_id
                               and model.geom(g).name.startswith("paint")], dtype=np.int32)
        if not len(self.tiles):
            raise UserError(f"the body {body!r} has no paint tiles (geoms named paint*)")
        self.nozzle = nozzle or SprayNozzle()
        self.colour = np.array(colour, dtype=np.float64)
        self._clean = model.geom_rgba[self.tiles].copy()
        # each tile's outward normal in its own frame: along its thinnest axis, away from the body
        thin = np.argmin(model.geom_size[self.tiles], axis=1)
        local = np.zeros((len(self.tiles), 3))
        local[np.arange(len(self.tiles)), thin] = 1.0
        outward = np.einsum("ij,ij->i", local, model.geom_pos[self.tiles]) < 0
        local[outward] *= -1.0  # (tiles' frames are aligned with the body's in the scene)
        self._normal_local = local
        self.deposit = np.zeros(len(self.tiles))
        self._ray_hit = np.zeros(1, dtype=np.int32)

    def reset(self) -> None:
        """Every tile clean again."""
        self.deposit[:] = 0.0
        self.model.geom_rgba[self.tiles] = self._clean

    @property
    def coverage(self) -> np.ndarray:
        """Per tile, the painted fraction of its colour, 1 - exp(-deposit)."""
        return -np.expm1(-self.deposit)

    @property
    def fraction(self) -> float:
        """The mean coverage of the tiles."""
        return float(self.coverage.mean())

    def spray(self, data: mujoco.MjData, position, axis, dt: float, exclude_body: int = -1) -> float:
        """Spray for ``dt`` seconds from a nozzle at world ``position`` pointing
        along the unit vector ``axis``; ``exclude_body`` is the nozzle's own body
        (its rays do not hit it). Returns the paint deposited."""
        nz = self.nozzle
        position = np.asarray(position, dtype=np.float64)
        axis = np.asarray(axis, dtype=np.float64)
        centres = data.geom_xpos[self.tiles]
        to_tile = centres - position
        r = np.linalg.norm(to_tile, axis=1)
        cos_axis = to_tile @ axis / np.maximum(r, 1e-9)
        rot = data.geom_xmat[self.tiles].reshape(-1, 3, 3)
        normals = np.einsum("kij,kj->ki", rot, self._normal_local)
        cos_face = -np.einsum("ij,ij->i", normals, to_tile) / np.maximum(r, 1e-9)
        reached = np.nonzero((cos_axis > nz.cos_cone) & (cos_face > 0) & (r < nz.reach) & (r > 1e-6))[0]
        total = 0.0
        for k in reached:
            if not self._visible(data, position, to_tile[k], self.tiles[k], exclude_body):
                continue
            theta = math.acos(min(1.0, cos_axis[k]))
            amount = nz.rate * dt * cos_face[k] / r[k] ** 2 * math.exp(-(theta / nz.spread) ** 2)
            self.deposit[k] += amount
            total += amount
        if total > 0.0:
            c = self.coverage[:, None]
            self.model.geom_rgba[self.tiles] = self._clean * (1.0 - c) + self.colour * c
        return total

    def _visible(self, data, position, to_tile, tile, exclude_body) -> bool:
        """Whether the first thing on the ray from the nozzle to the tile's
        centre is the tile (or its own body, whose tiles cover its faces)."""
        dist = mujoco.mj_ray(self.model, data, position, to_tile, None, 1, exclude_body, self._ray_hit)
        hit = int(self._ray_hit[0])
        return hit == tile or (hit >= 0 and self.model.geom_bodyid[hit] == self.body and dist >= 0.99)
