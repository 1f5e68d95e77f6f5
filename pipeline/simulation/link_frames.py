"""The iCub's link frames as a viewer draws them: the URDF's joint tree and its transforms.

A robotics viewer (Foxglove's URDF layer, rerun's URDF loader) draws each link of the URDF at
the frame of the same name; it needs, at every time, a transform parent link -> child link for
every joint between the root and a drawn link. ``LinkTree`` reads that tree from the official
model (icub-models, the file ``robot.model_file()`` names, unmodified) and computes the
transforms by forward kinematics: joint origin (xyz, rpy) then a rotation about the joint axis
by the joint's angle. The angles are the simulation's: the babbling joints and the wrist as
measured, every other revolute joint at the paper's pose (``robot.POSE_DEG``, 0 if absent),
where the simulation freezes it. ``world`` is the simulation's world frame; the robot's root
link sits at its origin (PyBullet's fixed base at the default pose).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.simulation.robot import ARM_JOINTS, POSE_DEG, WRIST_JOINTS, _axis_matrix, _rpy_matrix, model_file

WORLD = "world"
ROOT_LINK = "root_link"
# the right arm's links from the chest to the hand, in chain order (the URDF's names)
ARM_CHAIN = ("chest", "r_shoulder_1", "r_shoulder_2", "r_shoulder_3", "r_upper_arm", "r_elbow_1",
             "r_forearm", "r_wrist_1", "r_hand")


def quat_from_matrix(m: np.ndarray) -> tuple[float, float, float, float]:
    """Rotation matrix -> quaternion (x, y, z, w), w >= 0; from the largest of w, x, y, z
    (Shepperd's method: full precision, where square roots of small values lose half of it)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    k = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if k == 0:
        s = 2 * np.sqrt(1 + tr)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4)
    elif k == 1:
        s = 2 * np.sqrt(1 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif k == 2:
        s = 2 * np.sqrt(1 - m[0, 0] + m[1, 1] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2 * np.sqrt(1 - m[0, 0] - m[1, 1] + m[2, 2])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s)
    sign = -1.0 if q[3] < 0 else 1.0
    return tuple(float(sign * v) for v in q)


def matrix_from_quat(q) -> np.ndarray:
    """Quaternion (x, y, z, w) -> rotation matrix."""
    x, y, z, w = (float(v) for v in q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # "revolute", "continuous" or "fixed"
    parent: str
    child: str
    rotation: np.ndarray  # origin rpy as a matrix
    translation: np.ndarray  # origin xyz
    axis: np.ndarray  # unit axis in the child frame (revolute only)


class LinkTree:
    """The URDF's joints from the root to every link with a visual, in tree order."""

    def __init__(self, urdf: Path | None = None):
        self.urdf = Path(urdf) if urdf is not None else model_file()
        root = ET.parse(self.urdf).getroot()
        drawn = {l.get("name") for l in root.findall("link") if l.find("visual") is not None}
        joints = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
            rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
            axis_el = j.find("axis")
            axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()])
            norm = np.linalg.norm(axis)  # some fixed joints give an axis of 0 0 0
            joints[j.find("child").get("link")] = Joint(
                j.get("name"), j.get("type"), j.find("parent").get("link"), j.find("child").get("link"),
                _rpy_matrix(rpy), np.array(xyz), axis / norm if norm > 0 else axis)
        needed = set()
        for link in drawn:  # every joint on the way from the root to a drawn link
            while link in joints:
                needed.add(link)
                link = joints[link].parent
        order, seen = [], {ROOT_LINK}
        while len(order) < len(needed):  # parents before children
            for child in sorted(needed - {j.child for j in order}):
                if joints[child].parent in seen:
                    order.append(joints[child])
                    seen.add(child)
        self.joints: list[Joint] = order
        self.links: tuple[str, ...] = (ROOT_LINK, *(j.child for j in order))
        self.revolute = tuple(j.name for j in order if j.kind in ("revolute", "continuous"))
        self.moving = tuple(ARM_JOINTS.values()) + tuple(WRIST_JOINTS)
        self._pose_rad = {n: math.radians(POSE_DEG.get(n, 0.0)) for n in self.revolute}
        self._static = {j.name: self._local(j, self._pose_rad.get(j.name, 0.0)) for j in order
                        if j.name not in self.moving}
        self._static_quat = {n: quat_from_matrix(rot) for n, (rot, _) in self._static.items()}

    @staticmethod
    def _local(j: Joint, angle: float) -> tuple[np.ndarray, np.ndarray]:
        rot = j.rotation if j.kind == "fixed" else j.rotation @ _axis_matrix(j.axis, angle)
        return rot, j.translation

    def angles(self, moving_rad) -> dict[str, float]:
        """Every revolute joint's angle (rad): ``moving_rad`` for ``moving``, in that order
        (the four babbling joints, then the wrist), the paper's pose for the others."""
        out = dict(self._pose_rad)
        out.update(zip(self.moving, (float(v) for v in moving_rad)))
        return out

    def local(self, moving_rad) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """(parent, child, rotation, translation) of every joint of the tree, child in parent."""
        values = dict(zip(self.moving, (float(v) for v in moving_rad)))
        out = []
        for j in self.joints:
            rot, pos = self._static[j.name] if j.name in self._static else self._local(j, values[j.name])
            out.append((j.parent, j.child, rot, pos))
        return out

    def local_quaternions(self, moving_rad) -> list[tuple[str, str, np.ndarray, tuple[float, float, float, float]]]:
        """(parent, child, translation, rotation as quat_from_matrix's quaternion) of every joint
        of the tree, as ``local``; the joints that do not move are computed once."""
        values = dict(zip(self.moving, (float(v) for v in moving_rad)))
        out = []
        for j in self.joints:
            if j.name in self._static:
                out.append((j.parent, j.child, self._static[j.name][1], self._static_quat[j.name]))
            else:
                rot, pos = self._local(j, values[j.name])
                out.append((j.parent, j.child, pos, quat_from_matrix(rot)))
        return out

    def world_poses(self, moving_rad) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """link -> (rotation, position) in the world frame."""
        poses = {ROOT_LINK: (np.eye(3), np.zeros(3))}
        for parent, child, rot, pos in self.local(moving_rad):
            prot, ppos = poses[parent]
            poses[child] = (prot @ rot, ppos + prot @ pos)
        return poses
