"""The iCub model: URDF preparation, loading, joint maps and the paper's pose.

The official model (icub-models, iCubGazeboV2_5) is loaded with URDF_MERGE_FIXED_LINKS,
otherwise PyBullet's getLinkState fails on its 212 sensor and skin frames.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as p

from pipeline.layout import JOINTS, URDF_JOINTS

MODEL = "iCubGazeboV2_5"

# paper name -> URDF joint name (the four babbling joints of the right arm)
ARM_JOINTS: dict[str, str] = URDF_JOINTS
WRIST_JOINTS = ("r_wrist_prosup", "r_wrist_pitch", "r_wrist_yaw")
HAND_LINK = "r_hand"
HEAD_LINK = "head"

# Paper, 4.1: arm start pose, wrist neutral, neck turned 12 deg right and 12 deg down.
# On this model neck_yaw < 0 turns the gaze to the robot's right and neck_pitch < 0 down.
# The left arm rests beside the body, out of the eyes' view.
POSE_DEG: dict[str, float] = {
    "r_shoulder_pitch": -35.0, "r_shoulder_roll": 35.0, "r_shoulder_yaw": 0.0, "r_elbow": 50.0,
    "r_wrist_prosup": 0.0, "r_wrist_pitch": 0.0, "r_wrist_yaw": 0.0,
    "l_shoulder_pitch": 0.0, "l_shoulder_roll": 20.0, "l_shoulder_yaw": 0.0, "l_elbow": 15.0,
    "neck_pitch": -12.0, "neck_roll": 0.0, "neck_yaw": -12.0,
}
START_DEG: dict[str, float] = {j: POSE_DEG[ARM_JOINTS[j]] for j in JOINTS}

# The URDF's velocity limit is a placeholder (50000 rad/s); this is the project's limit for
# velocity commands, which params.yaml's u_max must not exceed.
SPEED_LIMIT_DEG_S: dict[str, float] = {j: 60.0 for j in JOINTS}

# Merged links drawn by the eye cameras. No other link (legs, waist, chest, shoulders, neck,
# head shell, left arm) showed in either eye's segmentation mask over babbling runs, and
# drawing them is what made one TinyRenderer image cost ~45 ms (docs/simulation.md).
RENDERED_LINKS = ("r_shoulder_3", "r_elbow_1", "r_forearm", "r_wrist_1", "r_hand")


def model_file() -> Path:
    import icub_models

    return Path(str(icub_models.get_model_file(MODEL)))


@contextlib.contextmanager
def quiet_stdio():
    """Silence PyBullet's C-level chatter (hundreds of lines per iCub load)."""
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


def _merged_parent(root: ET.Element) -> dict[str, str]:
    """URDF link -> the link it ends up in once fixed joints are merged."""
    parent = {}
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed":
            parent[joint.find("child").get("link")] = joint.find("parent").get("link")

    def top(name: str) -> str:
        while name in parent:
            name = parent[name]
        return name

    return {link.get("name"): top(link.get("name")) for link in root.findall("link")}


def _rpy_matrix(rpy) -> np.ndarray:
    r, pch, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(pch), 0, np.sin(pch)], [0, 1, 0], [-np.sin(pch), 0, np.cos(pch)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _matrix_rpy(m: np.ndarray) -> tuple[float, float, float]:
    pch = float(np.arcsin(-np.clip(m[2, 0], -1.0, 1.0)))
    if abs(m[2, 0]) < 1 - 1e-9:
        return float(np.arctan2(m[2, 1], m[2, 2])), pch, float(np.arctan2(m[1, 0], m[0, 0]))
    return float(np.arctan2(-m[1, 2], m[1, 1])), pch, 0.0  # gimbal lock: put all yaw in roll


def _axis_matrix(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _freeze_joints(root: ET.Element, moving: set[str]) -> None:
    """Turn every joint not in ``moving`` into a fixed joint at its POSE_DEG angle."""
    for joint in root.findall("joint"):
        name = joint.get("name")
        if joint.get("type") in ("revolute", "continuous") and name not in moving:
            origin = joint.find("origin")
            if origin is None:
                origin = ET.SubElement(joint, "origin")
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            rot = _rpy_matrix(rpy) @ _axis_matrix(axis, np.radians(POSE_DEG.get(name, 0.0)))
            origin.set("rpy", " ".join(repr(v) for v in _matrix_rpy(rot)))
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics"):
                for el in joint.findall(tag):
                    joint.remove(el)


def _add_fingertip(root: ET.Element, fingertip) -> None:
    """A sphere (x, y, z, radius; m, hand link frame) added to the hand link's collision
    geometry, beside its mesh: one rigid compound shape, so the sphere cannot give way under the
    arm's push (a sphere on a link of its own, on a locked joint, gave way by 4-7 mm: measured,
    docs/imitation.md). Only collision: the eyes see the same hand."""
    x, y, z, radius = (float(v) for v in fingertip)
    link = next(el for el in root.findall("link") if el.get("name") == HAND_LINK)
    collision = ET.SubElement(link, "collision", name="fingertip")
    ET.SubElement(collision, "origin", xyz=f"{x!r} {y!r} {z!r}", rpy="0 0 0")
    ET.SubElement(ET.SubElement(collision, "geometry"), "sphere", radius=repr(radius))


def prepared_urdf(render_only: bool = False, rigid_body: bool = False, fingertip=None) -> Path:
    """A copy of the model with absolute mesh paths and no Gazebo plugins, in a cache dir.

    ``render_only`` keeps visuals of RENDERED_LINKS only and drops every other link's visual
    and collision geometry (TinyRenderer draws a link's collision mesh when it has no
    visual), for the eye cameras' own render client.

    ``rigid_body`` freezes every joint but the right arm's and wrist's at the paper's pose:
    they never move, and as fixed joints they merge into one rigid body, which makes each
    physics step several times cheaper than holding 25 joints with motors.

    ``fingertip`` (x, y, z, radius; m in the hand link's frame) adds that contact sphere to the
    hand's collision shape (``_add_fingertip``); None leaves the model as it is. A render-only
    copy has no collision geometry to add it to.
    """
    if render_only:
        fingertip = None
    src = model_file()
    share = src.parents[2]  # .../share/iCub: what package://iCub stands for
    key = hashlib.sha1(f"v2{src}{src.stat().st_mtime_ns}{render_only}{rigid_body}{RENDERED_LINKS}"
                       f"{sorted(POSE_DEG.items())}{'' if fingertip is None else tuple(map(float, fingertip))}".encode())
    out = Path(tempfile.gettempdir()) / "icub_mvae_urdf" / key.hexdigest()[:16] / "model.urdf"
    if out.exists():
        return out
    tree = ET.parse(src)
    root = tree.getroot()
    for gz in root.findall("gazebo"):
        root.remove(gz)
    # frames with no <inertial> (sensors, skin patches) would get PyBullet's default of 1 kg
    # each: 20 of them merged into the forearm make it weigh 25 kg
    for link in root.findall("link"):
        if link.find("inertial") is None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value="1e-6")
            ET.SubElement(inertial, "inertia", ixx="1e-12", ixy="0", ixz="0", iyy="1e-12", iyz="0", izz="1e-12")
    merged = _merged_parent(root)  # before freezing: RENDERED_LINKS names the articulated links
    if rigid_body:
        _freeze_joints(root, set(ARM_JOINTS.values()) | set(WRIST_JOINTS))
    for link in root.findall("link"):
        keep = merged[link.get("name")] in RENDERED_LINKS
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                if render_only and not keep:
                    link.remove(el)
                    continue
                mesh = el.find("geometry/mesh")
                if mesh is not None:
                    mesh.set("filename", mesh.get("filename").replace("package://iCub", str(share)))
    if fingertip is not None:
        _add_fingertip(root, fingertip)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".tmp{os.getpid()}")
    tree.write(tmp)
    os.replace(tmp, out)  # atomic: a concurrent loader never reads half a file
    return out


class Robot:
    """The loaded iCub in one client, with name -> index maps."""

    def __init__(self, client: int, render_only: bool = False, rigid_body: bool = False,
                 self_collision: bool = False, fingertip=None):
        self.client = client
        flags = p.URDF_MERGE_FIXED_LINKS
        if self_collision:
            flags |= p.URDF_USE_SELF_COLLISION
        with quiet_stdio():
            self.id = p.loadURDF(str(prepared_urdf(render_only, rigid_body, fingertip)), useFixedBase=True, flags=flags,
                                 physicsClientId=client)
        n = p.getNumJoints(self.id, physicsClientId=client)
        infos = [p.getJointInfo(self.id, j, physicsClientId=client) for j in range(n)]
        self.joint = {i[1].decode(): i[0] for i in infos}
        self.link = {i[12].decode(): i[0] for i in infos}
        self.link["root_link"] = -1
        self.arm = [self.joint[ARM_JOINTS[j]] for j in JOINTS]
        self.hand = self.link[HAND_LINK]
        self.head = self.link.get(HEAD_LINK)  # merged into the body when rigid_body
        self.num_joints = n

    def reset_pose(self, arm_deg: dict[str, float] | None = None) -> None:
        pose = dict(POSE_DEG)
        for j, v in (arm_deg or {}).items():
            pose[ARM_JOINTS[j]] = v
        for name, idx in self.joint.items():
            p.resetJointState(self.id, idx, np.radians(pose.get(name, 0.0)),
                              physicsClientId=self.client)

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and 3x3 rotation of a link frame."""
        if link == -1:
            pos, quat = p.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        else:
            s = p.getLinkState(self.id, link, computeForwardKinematics=True,
                               physicsClientId=self.client)
            pos, quat = s[4], s[5]
        rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.array(pos), rot


def link_mesh(link_name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V x 3, m, in the URDF link frame) and triangles (T x 3) of a link's visual mesh.

    Read from the binary STL the URDF names, placed by the visual's origin (rpy is zero for
    the iCub's arm links, which the code checks).
    """
    root = ET.parse(prepared_urdf()).getroot()
    link = next(l for l in root.findall("link") if l.get("name") == link_name)
    visual = link.find("visual")
    origin = visual.find("origin")
    xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    if np.any(rpy != 0):
        raise ValueError(f"{link_name}: visual origin has a rotation, not handled")
    mesh = visual.find("geometry/mesh")
    scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
    verts, tris = read_stl(mesh.get("filename"))
    return verts * scale + xyz, tris


def read_stl(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V x 3, the file's units) and triangles (T x 3) of a binary STL file; ValueError
    if it is not one (an ASCII STL, or a size that does not match its triangle count)."""
    raw = Path(path).read_bytes()
    if len(raw) < 84:
        raise ValueError(f"{path}: not a binary STL file ({len(raw)} bytes)")
    n = int(np.frombuffer(raw, dtype="<u4", count=1, offset=80)[0])
    if len(raw) < 84 + 50 * n:
        raise ValueError(f"{path}: not a binary STL file ({len(raw)} bytes for {n} triangles)")
    rec = np.frombuffer(raw, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                        count=n, offset=84)
    corners = rec["v"].reshape(-1, 3).astype(np.float64)
    verts, tris = np.unique(corners, axis=0, return_inverse=True)
    return verts, tris.reshape(-1, 3)


def urdf_arm_limits_deg() -> dict[str, tuple[float, float]]:
    """The model's position limits of the four babbling joints, in degrees (read from the URDF)."""
    root = ET.parse(model_file()).getroot()
    out = {}
    for joint in root.findall("joint"):
        for name, urdf_name in ARM_JOINTS.items():
            if joint.get("name") == urdf_name:
                lim = joint.find("limit")
                out[name] = (float(np.degrees(float(lim.get("lower")))),
                             float(np.degrees(float(lim.get("upper")))))
    return out
