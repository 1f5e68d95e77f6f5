"""The robot's eyes during an observation: the babbling's render client (``scene.View``: the
same cameras and renderer), with the robot's arm put where neither eye sees it
(``ROBOT_REST_DEG``) and another agent's body drawn (a ``Figure``: ``HumanArmBody``,
``GloveBody``); its ground truth is the other agent's hand."""

from __future__ import annotations

import math
from typing import Callable, Protocol

import numpy as np

from pipeline.layout import JOINTS
from pipeline.simulation import cameras, piano
from pipeline.simulation.robot import WRIST_JOINTS
from pipeline.simulation.scene import SceneConfig, View

# The robot's right arm during an observation: hanging beside the body, as its left arm
# rests (robot.POSE_DEG), so that neither eye sees any of it (tests check both the hand's
# projection and the segmentation). Wrist joints at 0.
ROBOT_REST_DEG = {"shoulder_pitch": 0.0, "shoulder_roll": 20.0, "shoulder_yaw": 0.0, "elbow": 15.0}


class Figure(Protocol):
    """An agent's body in a render client: its body id, hand link and hand pose."""

    id: int
    hand: int  # link index (-1: the base)
    hand_point: np.ndarray  # the tracked hand point, hand link frame

    def set_state(self, state) -> None: ...

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]: ...


def robot_rest_joints() -> list[float]:
    """The robot's arm and wrist joints (rad, View.mirrored order) during an observation."""
    return [math.radians(ROBOT_REST_DEG[j]) for j in JOINTS] + [0.0] * len(WRIST_JOINTS)


class ObserverView(View):
    """The babbling's render client (the same eyes and renderer) with the robot's arm at
    rest out of view and another agent drawn (``figure(client)``: its body, loaded after the
    robot's and the keyboard's); ``ground_truth`` and ``look`` describe the other agent's hand."""

    def __init__(self, config: SceneConfig, figure: Callable[[int], Figure]):
        super().__init__(config)
        super().set_state(robot_rest_joints(), [0.0] * piano.NUM_KEYS)
        self.robot_pixels_seen = {n: 0 for n in self.eyes}  # robot pixels in the last look()
        self.figure = figure(self.client)
        self.body, self.hand_link = self.figure.id, self.figure.hand
        self.hand_point = self.figure.hand_point

    def set_state(self, agent_state, keys) -> None:
        """The other agent's state (its figure's: joints, or the glove's pose) and the keys (m)."""
        self.figure.set_state(agent_state)
        self.piano.set_positions(keys)

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.figure.hand_pose()

    def hand_position(self) -> np.ndarray:
        pos, rot = self.hand_pose()
        return pos + rot @ self.hand_point

    def robot_hand_position(self) -> np.ndarray:
        return View.hand_position(self)

    def look(self, name: str):
        """The image, the other agent's hand pixels and their centroid (as View.look)."""
        rgb, seg = cameras.render(self.eyes[name], self.client)
        hand_px, visible = cameras.seen_link(seg, self.body, self.hand_link)
        self.robot_pixels_seen[name] = int(cameras.body_mask(seg, self.robot.id).sum())
        return rgb, hand_px, visible

    def robot_pixels(self, name: str) -> int:
        """Pixels of any robot link in this eye's image (the robot's arm must show in neither)."""
        _, seg = cameras.render(self.eyes[name], self.client)
        return int(cameras.body_mask(seg, self.robot.id).sum())

    def robot_hand_in_view(self) -> dict[str, bool]:
        hand = self.robot_hand_position()
        return {n: bool(e.sees(*e.project(hand))) for n, e in self.eyes.items()}
