"""The other agents' bodies: a seated adult's right arm and a gloved hand, their geometry and
the hand's playing orientation.

Both wear a grey glove (the iCub hand's 0.9 grey), so that the robot's grey-blob tracker
finds their hand as it finds its own; the rest of the person (blue shirt, skin) is not grey.
``assets/human_arm.urdf``: 6 joints, adult lengths, its own layout, curled fingers;
``assets/glove.urdf``: the same hand with no arm. ``HumanArmBody`` and ``GloveBody`` load
them in a PyBullet client and say where the hand is (the ``Figure`` an ``ObserverView``
draws).

World frame: the robot's root (x back, y to the robot's right, z up). The keyboard's key
tops are at ``keyboard_position``; the person faces the robot (+x).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as p

from pipeline.simulation import piano

ASSETS = Path(__file__).with_name("assets")
HUMAN_ARM_URDF = ASSETS / "human_arm.urdf"
GLOVE_URDF = ASSETS / "glove.urdf"
HAND_LINK = "hand"
GLOVE_MATERIAL = "glove"

HUMAN_JOINTS = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow",
                "forearm_pronation", "wrist_flexion")
# IK rest posture (rad): a relaxed seated player's arm (forearm forward, elbow bent)
HUMAN_REST = (0.6, 0.15, 0.0, 1.3, 0.0, 0.0)
HUMAN_FORCE = {"shoulder_flexion": 80.0, "shoulder_abduction": 80.0, "shoulder_rotation": 60.0,
               "elbow": 60.0, "forearm_pronation": 20.0, "wrist_flexion": 15.0}  # N m, motor limits
FINGER_PITCH_DEG = 35.0  # the fingers point forward (+x) and this far down while playing
HAND_YAW_GAIN = 0.6  # the hand's yaw: this share of the shoulder-to-fingertip direction's


# --- geometry ---------------------------------------------------------------------------

def _floats(text: str | None, default="0 0 0") -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def hand_geometry(urdf: Path = HUMAN_ARM_URDF) -> dict:
    """The hand link's glove boxes (link frame): centres, sizes; and its fingertip sphere."""
    root = ET.parse(urdf).getroot()
    link = next((l for l in root.findall("link") if l.get("name") == HAND_LINK), None)
    if link is None:
        raise ValueError(f"{urdf}: no link '{HAND_LINK}'")
    boxes = []
    for vis in link.findall("visual"):
        box = vis.find("geometry/box")
        mat = vis.find("material")
        if box is None or mat is None or mat.get("name") != GLOVE_MATERIAL:
            raise ValueError(f"{urdf}: the hand's visuals must be glove-coloured boxes")
        origin = vis.find("origin")
        if origin is not None and np.any(_floats(origin.get("rpy")) != 0):
            raise ValueError(f"{urdf}: a hand visual has a rotation, not handled")
        boxes.append((_floats(origin.get("xyz") if origin is not None else None), _floats(box.get("size"))))
    tip = None
    col = link.find("collision")
    if col is not None:
        tip = (_floats(col.find("origin").get("xyz")), float(col.find("geometry/sphere").get("radius")))
    return {"boxes": boxes, "fingertip": tip}


def hand_centre(urdf: Path = HUMAN_ARM_URDF) -> np.ndarray:
    """Volume-weighted centroid of the glove's boxes (hand link frame): the tracked hand point,
    as the mesh centroid is for the robot's hand."""
    boxes = hand_geometry(urdf)["boxes"]
    vol = np.array([np.prod(s) for _, s in boxes])
    return (np.array([c for c, _ in boxes]) * vol[:, None]).sum(0) / vol.sum()


def key_top(i: int, keyboard_position) -> np.ndarray:
    """World centre of key i's top surface, at rest (piano.keyboard_urdf's layout)."""
    kp = np.asarray(keyboard_position, dtype=float)
    y = (i - (piano.NUM_KEYS - 1) / 2) * piano.KEY_PITCH
    return kp + np.array([(piano.CASE_LENGTH - piano.KEY_LENGTH) / 2, y, 0.0])


def playing_rotation(finger_pitch_deg: float = FINGER_PITCH_DEG, yaw_deg: float = 0.0,
                     roll_deg: float = 0.0) -> np.ndarray:
    """Hand-frame axes in the world (columns) with the fingers pointing +x turned by yaw
    (about z), tilted down by pitch, the palm down, then rolled about the fingers."""
    th, ps, ph = (math.radians(a) for a in (finger_pitch_deg, yaw_deg, roll_deg))
    fingers = np.array([math.cos(th) * math.cos(ps), math.cos(th) * math.sin(ps), -math.sin(th)])
    z = -fingers  # the fingers point along the hand's -z
    palm = np.array([-math.sin(th) * math.cos(ps), -math.sin(th) * math.sin(ps), -math.cos(th)])  # +x: down
    x = math.cos(ph) * palm + math.sin(ph) * np.cross(z, palm)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


# Kept rather than scipy's Rotation.from_matrix(m).as_quat(): scipy's differs in the last bit
# for about two rotations in three and in sign for some, and this quaternion is PyBullet's IK
# target and the glove's pose, whose last bits reach the recorded images and ground truth.
def quat_from_matrix(m: np.ndarray) -> tuple[float, float, float, float]:
    """Rotation matrix -> quaternion (x, y, z, w), robust for any angle."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    return tuple(float(v) for v in q)



# --- bodies in a client -------------------------------------------------------------

def _joint_map(body: int, client: int) -> dict[str, int]:
    n = p.getNumJoints(body, physicsClientId=client)
    return {p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j for j in range(n)}


def _link_map(body: int, client: int) -> dict[str, int]:
    n = p.getNumJoints(body, physicsClientId=client)
    out = {p.getBodyInfo(body, physicsClientId=client)[0].decode(): -1}
    out.update({p.getJointInfo(body, j, physicsClientId=client)[12].decode(): j for j in range(n)})
    return out


class HumanArmBody:
    """The human arm loaded in one client."""

    def __init__(self, client: int, shoulder_position):
        self.client = client
        self.id = p.loadURDF(str(HUMAN_ARM_URDF), basePosition=[float(v) for v in shoulder_position],
                             useFixedBase=True, physicsClientId=client)
        jmap = _joint_map(self.id, client)
        self.joints = [jmap[j] for j in HUMAN_JOINTS]
        self.hand = _link_map(self.id, client)[HAND_LINK]
        infos = [p.getJointInfo(self.id, j, physicsClientId=client) for j in self.joints]
        self.lower = [i[8] for i in infos]
        self.upper = [i[9] for i in infos]
        self.hand_point = hand_centre(HUMAN_ARM_URDF)

    def set_positions(self, q) -> None:
        for j, a in zip(self.joints, q):
            p.resetJointState(self.id, j, float(a), physicsClientId=self.client)

    set_state = set_positions  # an ObserverView's Figure: the state is the joints

    def positions(self) -> list[float]:
        return [s[0] for s in p.getJointStates(self.id, self.joints, physicsClientId=self.client)]

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        s = p.getLinkState(self.id, self.hand, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(s[4]), np.array(p.getMatrixFromQuaternion(s[5])).reshape(3, 3)


class GloveBody:
    """The glove loaded in one client, its pose set directly (no joints)."""

    def __init__(self, client: int):
        self.client = client
        self.id = p.loadURDF(str(GLOVE_URDF), useFixedBase=True, physicsClientId=client)
        self.hand = -1
        self.hand_point = hand_centre(GLOVE_URDF)

    def set_state(self, state) -> None:
        """``state``: the hand link frame's position and quaternion (x, y, z, w)."""
        p.resetBasePositionAndOrientation(self.id, state[:3], state[3:], physicsClientId=self.client)

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = p.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
