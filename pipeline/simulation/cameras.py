"""The two eye cameras on the iCub's head: poses, intrinsics, rendering, projection.

On the `head` link z is the gaze, y is up and x points to the robot's left. The eyes sit at
(0, 0.1049, 0.0456) m from `head`, 0.034 m either side along x (iCub baseline 0.068 m), and
are tilted down about the head's x axis by ``tilt_deg`` (the real iCub's eyes tilt too).
Optical frames follow the usual convention: x right in the image, y down, z forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from pipeline.layout import EYES  # noqa: F401 (read as cameras.EYES)

WIDTH, HEIGHT = 320, 240
FX = FY = 257.34
CX, CY = 160.0, 120.0
EYE_CENTRE = np.array([0.0, 0.1049, 0.0456])  # on `head`
HALF_BASELINE = 0.034

# head (x left, y up, z gaze) -> optical (x right, y down, z gaze)
_HEAD_TO_OPTICAL = np.diag([-1.0, -1.0, 1.0])


def intrinsics() -> np.ndarray:
    return np.array([[FX, 0.0, CX], [0.0, FY, CY], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Eye:
    name: str
    position: np.ndarray  # world, m
    rotation: np.ndarray  # optical frame axes in world (columns)
    near: float
    far: float

    def view_matrix(self) -> tuple[float, ...]:
        forward, down = self.rotation[:, 2], self.rotation[:, 1]
        return p.computeViewMatrix(self.position, self.position + forward, -down)

    def projection_matrix(self) -> tuple[float, ...]:
        # OpenGL frustum from the pinhole intrinsics; the principal point is the centre
        n, f = self.near, self.far
        left, right = -CX * n / FX, (WIDTH - CX) * n / FX
        bottom, top = -(HEIGHT - CY) * n / FY, CY * n / FY
        return p.computeProjectionMatrix(left, right, bottom, top, n, f)

    def project(self, point: np.ndarray) -> tuple[float, float, float]:
        """Exact pixel (u, v) and depth (m along the gaze) of a world point."""
        c = self.rotation.T @ (np.asarray(point) - self.position)
        return CX + FX * c[0] / c[2], CY + FY * c[1] / c[2], float(c[2])

    def sees(self, u: float, v: float, depth: float) -> bool:
        return depth > self.near and 0.0 <= u < WIDTH and 0.0 <= v < HEIGHT


def eyes_from_head(head_pos: np.ndarray, head_rot: np.ndarray, tilt_deg: float,
                   version_deg: float, near: float, far: float) -> dict[str, Eye]:
    """Both eyes share one gaze: tilted down by ``tilt_deg``, then turned right by
    ``version_deg`` (the iCub's eye tilt and version joints; no vergence)."""
    t, s = np.radians(tilt_deg), np.radians(-version_deg)
    # about the head's x axis, +t turns the gaze (z) towards -y: down
    tilt = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    # about the head's y axis, a negative angle turns the gaze towards -x: the robot's right
    version = np.array([[np.cos(s), 0, np.sin(s)], [0, 1, 0], [-np.sin(s), 0, np.cos(s)]])
    rot = head_rot @ version @ tilt @ _HEAD_TO_OPTICAL
    eyes = {}
    for name, side in (("left", 1.0), ("right", -1.0)):
        offset = EYE_CENTRE + np.array([side * HALF_BASELINE, 0.0, 0.0])
        eyes[name] = Eye(name, head_pos + head_rot @ offset, rot, near, far)
    return eyes


def render(eye: Eye, client: int, segmentation: bool = True):
    """RGB image (H x W x 3, uint8) and, if asked, the object/link segmentation mask."""
    flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation else p.ER_NO_SEGMENTATION_MASK
    _, _, rgba, _, seg = p.getCameraImage(WIDTH, HEIGHT, eye.view_matrix(), eye.projection_matrix(),
                                          renderer=p.ER_TINY_RENDERER, shadow=0, flags=flags,
                                          physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(HEIGHT, WIDTH, 4)[:, :, :3]
    return rgb, (np.asarray(seg).reshape(HEIGHT, WIDTH) if segmentation else None)


def render_buffers(eye: Eye, client: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The renderer's RGBA image (H x W x 4, uint8), depth buffer (H x W, float32, 0-1, larger
    farther) and object/link segmentation mask (H x W, int32), as ``render`` draws them."""
    _, _, rgba, depth, seg = p.getCameraImage(WIDTH, HEIGHT, eye.view_matrix(), eye.projection_matrix(),
                                              renderer=p.ER_TINY_RENDERER, shadow=0,
                                              flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                                              physicsClientId=client)
    return (np.asarray(rgba, dtype=np.uint8).reshape(HEIGHT, WIDTH, 4), np.asarray(depth).reshape(HEIGHT, WIDTH),
            np.asarray(seg).reshape(HEIGHT, WIDTH))


def link_mask(seg: np.ndarray, body: int, link: int) -> np.ndarray:
    """Pixels of one link in a segmentation mask from ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX
    (a pixel's value: body + ((link + 1) << 24); -1 where nothing is drawn)."""
    if 0 <= body < (1 << 24) and -1 <= link < 127:
        return seg == body + ((link + 1) << 24)
    valid = seg >= 0
    return valid & ((seg & ((1 << 24) - 1)) == body) & (((seg >> 24) - 1) == link)


def body_mask(seg: np.ndarray, body: int) -> np.ndarray:
    """Pixels of any link of one body in such a segmentation mask."""
    return (seg >= 0) & ((seg & ((1 << 24) - 1)) == body)


def seen_link(seg: np.ndarray, body: int, link: int) -> tuple[int, tuple[float, float]]:
    """How many pixels of one link an image shows, and their centroid (u, v) in pixel centres,
    the exact projection's convention (0 = the left / top edge); NaN when none."""
    mask = link_mask(seg, body, link)
    per_col = np.count_nonzero(mask, axis=0)
    n = int(per_col.sum())
    if not n:
        return 0, (float("nan"), float("nan"))
    per_row = np.count_nonzero(mask, axis=1)
    # the sums of the pixels' column and row indices are exact integers: their means are those
    # of np.nonzero's indices, to the last bit
    u = int(per_col @ np.arange(mask.shape[1])) / n
    v = int(per_row @ np.arange(mask.shape[0])) / n
    return n, (float(u + 0.5), float(v + 0.5))


def calibration(eye_name: str) -> dict:
    """K, R, P in ROS / Foxglove CameraCalibration form (no distortion, no rectification)."""
    k = intrinsics()
    # P = [K | -fx*B] for the right eye of a stereo pair expressed in the left eye's frame
    tx = 0.0 if eye_name == "left" else -FX * 2 * HALF_BASELINE
    proj = np.hstack([k, np.array([[tx], [0.0], [0.0]])])
    return {"K": k.ravel().tolist(), "R": np.eye(3).ravel().tolist(), "P": proj.ravel().tolist(),
            "D": [0.0] * 5, "distortion_model": "plumb_bob", "width": WIDTH, "height": HEIGHT}
