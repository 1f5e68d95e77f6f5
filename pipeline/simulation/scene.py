"""The babbling scene in two PyBullet clients: physics (Scene) and the eyes (View).

Scene holds the full robot (collisions, dynamics), the keyboard and the skin. View holds only
what the eyes can see (RENDERED_LINKS and the keyboard) and mirrors the arm's and keys'
positions before each pair of images: TinyRenderer's cost is in the triangles it draws, and
the legs, waist and head shell are most of them. Of what is left, the upper arm's mesh has
most of the triangles (11 466 of 14 000) and is out of an eye's view in most images: each
image leaves out the mesh shapes wholly outside that eye's view (``OutOfView``), which draw
no pixel, so the image is the same and costs a third less. The keyboard is the other half of
an image's cost, and its keys are still in most samples: while they are, each eye draws the
robot alone and lays it over the keyboard it drew alone earlier (``StillKeyboard``), pixel by
pixel by depth, which is what the renderer's depth test does with both in one image.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as p

from pipeline.layout import JOINTS
from pipeline.simulation import cameras
from pipeline.simulation.piano import Piano
from pipeline.simulation.robot import POSE_DEG, WRIST_JOINTS, Robot, read_stl
from pipeline.simulation.touch import Skin, hand_centre

ARM_TORQUE = 15.0  # N m, the arm's velocity controllers' limit: the keyboard can stop the arm
HOLD_FORCE = 500.0  # N m on the wrist joints, which hold the neutral pose
WRIST = WRIST_JOINTS

# Self-collision is checked only where babbling could drive the arm into the body (the
# frozen legs, torso, head and left arm are one rigid root_link); every other pair of links
# is filtered out (neighbours' meshes overlap at rest).
ARM_DISTAL = ("r_elbow_1", "r_forearm", "r_wrist_1", "r_hand")
BODY = ("root_link",)


@dataclass(frozen=True)
class SceneConfig:
    physics_rate: float = 240.0
    eye_tilt: float = 25.0
    eye_version: float = 15.0
    near_plane: float = 0.05
    far_plane: float = 3.0
    keyboard_position: tuple[float, float, float] = (-0.30, 0.20, -0.02)
    touch_threshold: float = 0.01
    fingertip: tuple[float, float, float, float] | None = None  # hand link frame, m: a contact sphere (robot.py)


# A shape is left out of an eye's image only when every vertex of its mesh projects at least
# this far outside the image on one side (and in front of the eye's near plane): the
# renderer's single-precision arithmetic moves a vertex by far less than a pixel.
OUT_OF_VIEW_MARGIN_PX = 4.0


def _matrix(quat) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)


class OutOfView:
    """The robot's mesh shapes in one render client, to leave out of an eye's image those that
    cannot draw a pixel in it.

    Each shape is kept as its mesh's vertices in its link's frame (PyBullet's visual frame is
    relative to the URDF link frame, which ``getLinkState`` gives as its 5th and 6th values). A
    shape is out of an eye's view when all its vertices are in front of the eye's near plane
    and beyond one border of the image by OUT_OF_VIEW_MARGIN_PX: then every one of its
    triangles projects outside the image and draws nothing. Each border is a plane through the
    eye, so the test is the vertices' extremes along five directions (the four borders' normals
    and the gaze), brought into the link's frame. Such a shape is made transparent (alpha 0:
    TinyRenderer skips it) for that image and given its colour back after it (``_left_out``),
    so the client's state between images is unchanged.
    """

    def __init__(self, body: int, client: int):
        self.body, self.client = body, client
        self.shapes = []  # (link, shape index within the link, rgba, vertices in the link frame, 3 x V)
        index: dict[int, int] = {}
        for s in p.getVisualShapeData(body, physicsClientId=client):
            link = s[1]
            i = index[link] = index.get(link, -1) + 1
            name = s[4].decode()
            if s[2] != p.GEOM_MESH or not name.lower().endswith(".stl"):
                continue  # drawn always
            try:
                verts, _ = read_stl(name)
            except ValueError:
                continue
            verts = np.asarray(s[5]) + (verts * np.asarray(s[3])) @ _matrix(s[6]).T
            self.shapes.append((link, i, list(s[7]), np.ascontiguousarray(verts.T)))  # 3 x V
        self.links = sorted({sh[0] for sh in self.shapes})

    @staticmethod
    def _directions(eye: cameras.Eye) -> np.ndarray:
        """3 x 5, world: a point c (optical frame, z > 0) is beyond the left border by the margin
        when n0 . c < 0, the right when n1 . c > 0, the top when n2 . c < 0, the bottom when
        n3 . c > 0 (u = CX + FX x / z, v = CY + FY y / z); n4 is the gaze (depth)."""
        m = OUT_OF_VIEW_MARGIN_PX
        x, y, z = eye.rotation.T
        return np.stack([cameras.FX * x + (cameras.CX + m) * z, cameras.FX * x + (cameras.CX - cameras.WIDTH - m) * z,
                         cameras.FY * y + (cameras.CY + m) * z, cameras.FY * y + (cameras.CY - cameras.HEIGHT - m) * z,
                         z], axis=1)

    def hidden(self, eye: cameras.Eye) -> list[int]:
        """Indices (into ``shapes``) of the shapes wholly out of ``eye``'s view."""
        states = p.getLinkStates(self.body, self.links, computeForwardKinematics=True,
                                 physicsClientId=self.client)
        pose = {l: (np.asarray(st[4]), _matrix(st[5])) for l, st in zip(self.links, states)}
        dirs = self._directions(eye)
        out = []
        for n, (link, _, _, verts) in enumerate(self.shapes):
            pos, rot = pose[link]
            # vertex v is at pos + rot v (world): dirs . (that - eye), 5 x V (this way round: fast)
            along = (dirs.T @ rot) @ verts
            offset = (pos - eye.position) @ dirs
            low, high = along.min(axis=1) + offset, along.max(axis=1) + offset
            if low[4] > eye.near and (high[0] < 0 or low[1] > 0 or high[2] < 0 or low[3] > 0):
                out.append(n)
        return out

    def render(self, eye: cameras.Eye, draw=cameras.render):
        """``draw(eye, client)`` (``cameras.render``), the shapes out of the eye's view left out."""
        with _left_out(self.client, [(self.body, *self.shapes[n][:3]) for n in self.hidden(eye)]):
            return draw(eye, self.client)


def _visual_shapes(body: int, client: int) -> list[tuple[int, int, int, list[float]]]:
    """(body, link, shape index within the link, rgba) of each of a body's visual shapes."""
    out, index = [], {}
    for s in p.getVisualShapeData(body, physicsClientId=client):
        i = index[s[1]] = index.get(s[1], -1) + 1
        out.append((body, s[1], i, list(s[7])))
    return out


@contextmanager
def _left_out(client: int, shapes):
    """Shapes (body, link, shape index, rgba) made transparent, which TinyRenderer skips, and
    given their colours back after the block."""
    for body, link, i, rgba in shapes:
        p.changeVisualShape(body, link, shapeIndex=i, rgbaColor=[*rgba[:3], 0.0], physicsClientId=client)
    try:
        yield
    finally:
        for body, link, i, rgba in shapes:
            p.changeVisualShape(body, link, shapeIndex=i, rgbaColor=rgba, physicsClientId=client)


class StillKeyboard:
    """An eye's image as the robot's image laid over the keyboard's, while the keys are still.

    TinyRenderer draws a pixel's colour and segmentation from the one fragment that passes its
    depth test last: the nearest (no shadows, no blending; a fragment's colour depends on its own
    object only). So an image of the robot alone (the keyboard left out) laid over an image of
    the keyboard alone, each pixel from the one whose depth is nearer, is the image of both; the
    depth buffer is a monotonic function of the depth the test compares, so an inequality in it
    is one in the test. Where both are drawn at the same depth buffer value the renderer's
    order would decide: that image is drawn whole instead.

    The keyboard's image is drawn when the keys are where they were at the eye's previous image
    (still for two images: the keys rest on their stops most of the time), and used while they
    stay there, to the bit; otherwise the image is drawn whole.
    """

    def __init__(self, client: int, robot: int, keyboard: int, out_of_view: OutOfView):
        self.client, self.out_of_view = client, out_of_view
        self.robot_shapes = _visual_shapes(robot, client)
        self.keyboard_shapes = _visual_shapes(keyboard, client)
        self._layer: dict[str, tuple] = {}  # eye -> (keys, rgba, depth, seg) of the keyboard alone
        self._last_keys: dict[str, tuple] = {}  # eye -> keys at its previous image
        self.counts = {"laid_over": 0, "whole": 0, "tied": 0}

    def _whole(self, eye: cameras.Eye):
        return self.out_of_view.render(eye)

    def render(self, name: str, eye: cameras.Eye, keys: tuple):
        """(rgb, seg) of the eye's image, ``keys`` the keys' positions the client is in."""
        layer = self._layer.get(name)
        if layer is None or layer[0] != keys:
            if self._last_keys.get(name) != keys:
                self._last_keys[name] = keys
                self._layer.pop(name, None)
                self.counts["whole"] += 1
                return self._whole(eye)
            with _left_out(self.client, self.robot_shapes):
                rgba, depth, seg = cameras.render_buffers(eye, self.client)
            layer = self._layer[name] = (keys, rgba.copy(), depth.copy(), seg.copy())
        _, k_rgba, k_depth, k_seg = layer
        with _left_out(self.client, self.keyboard_shapes):
            r_rgba, r_depth, r_seg = self.out_of_view.render(eye, cameras.render_buffers)
        robot, keyboard = r_seg >= 0, k_seg >= 0
        both = robot & keyboard
        if np.any(both & (r_depth == k_depth)):
            self.counts["tied"] += 1
            return self._whole(eye)
        take = keyboard & ~(both & (r_depth < k_depth))  # the keyboard where it is nearer or alone
        self.counts["laid_over"] += 1
        # a pixel's four bytes as one word: a quarter of the elements to choose from
        rgba = np.where(take, k_rgba.view(np.uint32)[:, :, 0], r_rgba.view(np.uint32)[:, :, 0])
        rgba = rgba[:, :, None].view(np.uint8)
        return rgba[:, :, :3], np.where(take, k_seg, r_seg)


class View:
    """The render client: what the eyes can see, posed from the physics client's state.

    It lives in its own client, so that it can run in another process (see
    pipeline.capture.render_worker); its output depends on the state it is given only.
    """

    def __init__(self, config: SceneConfig):
        self.config = config
        self.client = p.connect(p.DIRECT)
        self.robot = Robot(self.client, render_only=True)
        self.robot.reset_pose()
        self.piano = Piano(self.client, config.keyboard_position, dynamic=False)
        self.mirrored = self.robot.arm + [self.robot.joint[w] for w in WRIST]
        head_pos, head_rot = self.robot.link_pose(self.robot.head)
        self.eyes = cameras.eyes_from_head(head_pos, head_rot, config.eye_tilt, config.eye_version,
                                           config.near_plane, config.far_plane)
        self.hand_point = hand_centre()
        self.out_of_view = OutOfView(self.robot.id, self.client)
        self.still_keyboard = StillKeyboard(self.client, self.robot.id, self.piano.id, self.out_of_view)
        self.keys: tuple[float, ...] | None = None  # the keys' positions set last (m)

    def set_state(self, joints, keys) -> None:
        """Mirror the arm and wrist joints (rad, in ``mirrored`` order) and the keys (m)."""
        for idx, q in zip(self.mirrored, joints):
            p.resetJointState(self.robot.id, idx, float(q), physicsClientId=self.client)
        self.piano.set_positions(keys)
        self.keys = tuple(float(x) for x in keys)

    def hand_position(self) -> np.ndarray:
        """World position of the hand centre."""
        pos, rot = self.robot.link_pose(self.robot.hand)
        return pos + rot @ self.hand_point

    def look(self, name: str):
        """One eye's image (H x W x 3 RGB), the number of hand pixels in it, and the centroid
        (u, v) of those pixels (NaN when none): where the hand is *as seen*, with the parts
        hidden by the forearm or cut by the image border left out."""
        if self.keys is None:  # keys never set: where the keyboard loaded them
            rgb, seg = self.out_of_view.render(self.eyes[name])
        else:
            rgb, seg = self.still_keyboard.render(name, self.eyes[name], self.keys)
        hand_px, visible = cameras.seen_link(seg, self.robot.id, self.robot.hand)
        return rgb, hand_px, visible

    def ground_truth(self) -> dict:
        """Hand centre (world, m) and, per eye, its exact pixel, depth and whether in view."""
        hand = self.hand_position()
        out = {"position": hand}
        for name, eye in self.eyes.items():
            u, v, depth = eye.project(hand)
            out[name] = (u, v, depth, eye.sees(u, v, depth))
        return out

    def close(self) -> None:
        try:
            p.disconnect(physicsClientId=self.client)
        except p.error:
            pass


class Scene:
    """The physics client: the full robot, the keyboard and the skin."""

    def __init__(self, config: SceneConfig):
        self.config = config
        self.physics = p.connect(p.DIRECT)
        pc = self.physics
        p.setPhysicsEngineParameter(fixedTimeStep=1.0 / config.physics_rate,
                                    deterministicOverlappingPairs=1, physicsClientId=pc)
        p.setGravity(0, 0, -9.81, physicsClientId=pc)
        self.robot = Robot(pc, rigid_body=True, self_collision=True, fingertip=config.fingertip)
        self.robot.reset_pose()
        self._filter_self_collisions()
        self.piano = Piano(pc, config.keyboard_position)
        self.skin = Skin(pc, self.robot, config.touch_threshold)
        self.mirrored = self.robot.arm + [self.robot.joint[w] for w in WRIST]
        self.step_count = 0
        self._hold()

    # -- setup ---------------------------------------------------------------------------
    def _filter_self_collisions(self) -> None:
        r, pc = self.robot, self.physics
        links = sorted(r.link.values())
        checked = {(r.link[a], r.link[b]) for a in ARM_DISTAL for b in BODY}
        checked |= {(b, a) for a, b in checked}
        for i, a in enumerate(links):
            for b in links[i + 1:]:
                if (a, b) not in checked:
                    p.setCollisionFilterPair(r.id, r.id, a, b, 0, physicsClientId=pc)
        # pairs that already touch at the start pose would lock the arm: leave them out too
        for a, b in sorted(checked):
            if a < b and p.getClosestPoints(r.id, r.id, 0.0, linkIndexA=a, linkIndexB=b,
                                            physicsClientId=pc):
                p.setCollisionFilterPair(r.id, r.id, a, b, 0, physicsClientId=pc)

    def _hold(self) -> None:
        r, pc = self.robot, self.physics
        held = [idx for name, idx in sorted(r.joint.items()) if idx not in r.arm]
        targets = [np.radians(POSE_DEG.get(name, 0.0)) for name, idx in sorted(r.joint.items())
                   if idx not in r.arm]
        p.setJointMotorControlArray(r.id, held, p.POSITION_CONTROL, targetPositions=targets,
                                    forces=[HOLD_FORCE] * len(held), physicsClientId=pc)
        self.set_arm_velocity(np.zeros(len(JOINTS)))

    # -- acting --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.step_count / self.config.physics_rate

    def set_arm_velocity(self, u_deg_s) -> None:
        p.setJointMotorControlArray(self.robot.id, self.robot.arm, p.VELOCITY_CONTROL,
                                    targetVelocities=np.radians(u_deg_s).tolist(),
                                    forces=[ARM_TORQUE] * len(JOINTS), physicsClientId=self.physics)

    def set_arm_positions(self, q_deg) -> None:
        """Place the arm (tests and scene checks; babbling only sends velocities)."""
        for idx, q in zip(self.robot.arm, q_deg):
            p.resetJointState(self.robot.id, idx, np.radians(q), physicsClientId=self.physics)

    def step(self):
        """One physics step; returns the MIDI events it caused."""
        self.piano.apply_springs()
        p.stepSimulation(physicsClientId=self.physics)
        self.step_count += 1
        return self.piano.detect(self.step_count)

    # -- sensing -------------------------------------------------------------------------
    def arm_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint positions (deg) and velocities (deg/s), in JOINTS order."""
        states = p.getJointStates(self.robot.id, self.robot.arm, physicsClientId=self.physics)
        return (np.degrees([s[0] for s in states]), np.degrees([s[1] for s in states]))

    def view_state(self) -> tuple[list[float], list[float]]:
        """What a View needs: arm and wrist joint positions (rad) and key positions (m)."""
        states = p.getJointStates(self.robot.id, self.mirrored, physicsClientId=self.physics)
        return [s[0] for s in states], self.piano.positions().tolist()

    def close(self) -> None:
        try:
            p.disconnect(physicsClientId=self.physics)
        except p.error:
            pass
