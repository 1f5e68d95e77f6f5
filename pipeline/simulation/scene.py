"""The babbling scene in two PyBullet clients: physics (Scene) and the eyes (View).

Scene holds the full robot (collisions, dynamics), the keyboard and the skin. View holds only
what the eyes can see (RENDERED_LINKS and the keyboard) and mirrors the arm's and keys'
positions before each pair of images: TinyRenderer's cost is in the triangles it draws, and
the legs, waist and head shell are most of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from pipeline.layout import JOINTS
from pipeline.simulation import cameras
from pipeline.simulation.piano import Piano
from pipeline.simulation.robot import POSE_DEG, WRIST_JOINTS, Robot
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

    def set_state(self, joints, keys) -> None:
        """Mirror the arm and wrist joints (rad, in ``mirrored`` order) and the keys (m)."""
        for idx, q in zip(self.mirrored, joints):
            p.resetJointState(self.robot.id, idx, float(q), physicsClientId=self.client)
        self.piano.set_positions(keys)

    def hand_position(self) -> np.ndarray:
        """World position of the hand centre."""
        pos, rot = self.robot.link_pose(self.robot.hand)
        return pos + rot @ self.hand_point

    def look(self, name: str):
        """One eye's image (H x W x 3 RGB), the number of hand pixels in it, and the centroid
        (u, v) of those pixels (NaN when none): where the hand is *as seen*, with the parts
        hidden by the forearm or cut by the image border left out."""
        rgb, seg = cameras.render(self.eyes[name], self.client)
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
        self.robot = Robot(pc, rigid_body=True, self_collision=True)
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
