"""The camera of render: an orthographic view fitted to the mesh's bounding box.

    VIEWS                 name -> (direction from the camera to the mesh, screen up), world y up
    Camera(view, azimuth) right, up, forward (3,) unit vectors; azimuth (degrees) turns the camera
                          about the vertical (y) axis, counter-clockwise seen from above
    fit(cameras, lo, hi, width, height) -> (scale, centres)
        one pixel scale for all `cameras` (a turntable keeps its size), each camera's centre in
        its own screen plane: the projected bounding box (corners lo, hi) fills 90% of the
        smaller side, centred
    Camera.project(points, scale, centre, width, height) -> float64 (n, 3) screen x, y (pixels,
        y down) and depth (model units along forward, nearer is smaller)

So a picture depends only on the mesh's bounding box and the view: the same mesh gives the same
picture, and a unit cube seen from `front` is a centred square 0.9 * min(W, H) pixels wide.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import UsageError

VIEWS = {
    "front": ((0, 0, -1), (0, 1, 0)),
    "back": ((0, 0, 1), (0, 1, 0)),
    "left": ((1, 0, 0), (0, 1, 0)),
    "right": ((-1, 0, 0), (0, 1, 0)),
    "top": ((0, -1, 0), (0, 0, -1)),
    "bottom": ((0, 1, 0), (0, 0, 1)),
    "iso": ((-1, -1, -1), (0, 1, 0)),
}
GRID_VIEWS = ("front", "right", "top", "iso")   # the four tiles of `grid`, left to right, top down
FILL = 0.9


class Camera:
    def __init__(self, view: str, azimuth: float = 0.0):
        if view not in VIEWS:
            raise UsageError(f"unknown view '{view}' (choose from {', '.join(VIEWS)}, grid)")
        forward, up = (np.asarray(v, np.float64) for v in VIEWS[view])
        a = math.radians(azimuth)
        turn = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
        forward, up = turn @ forward, turn @ up
        self.forward = forward / np.linalg.norm(forward)
        right = np.cross(self.forward, up)
        self.right = right / np.linalg.norm(right)
        self.up = np.cross(self.right, self.forward)

    def plane(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) coordinates along right, up, forward."""
        return points @ np.stack([self.right, self.up, self.forward], axis=1)

    def project(self, points, scale: float, centre, width: int, height: int) -> np.ndarray:
        xyz = self.plane(points)
        xyz[:, 0] = 0.5 * width + (xyz[:, 0] - centre[0]) * scale
        xyz[:, 1] = 0.5 * height - (xyz[:, 1] - centre[1]) * scale
        return xyz


def box_corners(lo, hi) -> np.ndarray:
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                     for i in (0, 1) for j in (0, 1) for k in (0, 1)], np.float64)


def fit(cameras, lo, hi, width: int, height: int):
    corners = box_corners(lo, hi)
    extent = np.zeros(2)
    centres = []
    for camera in cameras:
        p = camera.plane(corners)[:, :2]
        a, b = p.min(axis=0), p.max(axis=0)
        extent = np.maximum(extent, b - a)
        centres.append(0.5 * (a + b))
    sides = [FILL * n / e for n, e in zip((width, height), extent, strict=True) if e > 0]
    scale = min(sides) if sides else 1.0
    return scale, centres
