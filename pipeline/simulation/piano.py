"""A small piano keyboard: spring-loaded keys that sound a MIDI note when pressed.

Each white key is a prismatic joint along world z (travel TRAVEL m). A spring-damper with a
preload (applied as a joint force every physics step) holds it up against its top stop; the
hand pushes it down against the spring to its bottom stop (the joint limit). A key sounds its
note when its depression passes ON_FRACTION of the travel, with a MIDI velocity from the
key's speed at that instant, and is released (note-off) below OFF_FRACTION: the gap between
the two keeps contact chatter from retriggering the note.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

# C major white keys from C4 (MIDI 60) upwards
WHITE_STEPS = (0, 2, 4, 5, 7, 9, 11)
NUM_KEYS = 10
FIRST_NOTE = 60
KEY_PITCH = 0.024  # m between key centres (a toy keyboard: narrower than 23.5 mm + gaps)
KEY_WIDTH = 0.022
KEY_LENGTH = 0.12
KEY_HEIGHT = 0.015
KEY_MASS = 0.02
CASE_LENGTH = 0.16
CASE_HEIGHT = 0.04
TRAVEL = 0.010  # m
STIFFNESS = 150.0  # N/m
DAMPING = 1.0  # N s/m
PRELOAD = 0.6  # N, above the key's weight (0.2 N): a resting key sits on its top stop
# a note sounds near the bottom of the travel, as a keyboard's velocity switch closes: with 0.6,
# 58 % of the robot's touched samples sounded, against the real robot's 44 % (docs/simulation.md)
ON_FRACTION, OFF_FRACTION = 0.9, 0.3
FULL_VELOCITY_SPEED = 0.15  # m/s of key travel that maps to MIDI velocity 127


def notes() -> list[int]:
    return [FIRST_NOTE + 12 * (i // 7) + WHITE_STEPS[i % 7] for i in range(NUM_KEYS)]


def keyboard_urdf() -> str:
    """URDF text: a fixed case with NUM_KEYS keys across its width (along y)."""
    width = NUM_KEYS * KEY_PITCH + 0.02
    case_top = -KEY_HEIGHT - TRAVEL - 0.002  # below the key tops (the keyboard's origin)
    parts = [f"""<robot name="keyboard">
  <material name="case"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="key"><color rgba="0.96 0.95 0.9 1"/></material>
  <link name="case">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 {case_top - CASE_HEIGHT / 2}"/>
      <geometry><box size="{CASE_LENGTH} {width} {CASE_HEIGHT}"/></geometry><material name="case"/></visual>
    <collision><origin xyz="0 0 {case_top - CASE_HEIGHT / 2}"/>
      <geometry><box size="{CASE_LENGTH} {width} {CASE_HEIGHT}"/></geometry></collision>
  </link>"""]
    for i in range(NUM_KEYS):
        y = (i - (NUM_KEYS - 1) / 2) * KEY_PITCH
        # key i runs from the robot's left (low notes, -y) to its right (+y)
        parts.append(f"""
  <link name="key_{i}">
    <inertial><origin xyz="0 0 {-KEY_HEIGHT / 2}"/><mass value="{KEY_MASS}"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial>
    <visual><origin xyz="0 0 {-KEY_HEIGHT / 2}"/>
      <geometry><box size="{KEY_LENGTH} {KEY_WIDTH} {KEY_HEIGHT}"/></geometry><material name="key"/></visual>
    <collision><origin xyz="0 0 {-KEY_HEIGHT / 2}"/>
      <geometry><box size="{KEY_LENGTH} {KEY_WIDTH} {KEY_HEIGHT}"/></geometry></collision>
  </link>
  <joint name="key_{i}" type="prismatic">
    <parent link="case"/><child link="key_{i}"/>
    <origin xyz="{(CASE_LENGTH - KEY_LENGTH) / 2} {y} 0"/><axis xyz="0 0 1"/>
    <limit lower="{-TRAVEL}" upper="0" effort="100" velocity="1"/>
  </joint>""")
    parts.append("\n</robot>\n")
    return "".join(parts)


def _urdf_path() -> str:
    text = keyboard_urdf()
    path = os.path.join(tempfile.gettempdir(), "icub_mvae_urdf", f"keyboard_{hashlib.sha1(text.encode()).hexdigest()[:16]}.urdf")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.tmp{os.getpid()}"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    return path


@dataclass
class MidiEvent:
    step: int  # physics step at which it happened
    kind: str  # "note_on" or "note_off"
    key: int
    note: int
    velocity: int  # 1-127 for note_on, 0 for note_off


class Piano:
    """The keyboard in one client; ``step`` applies the springs and detects notes."""

    def __init__(self, client: int, position, dynamic: bool = True):
        self.client = client
        self.position = np.asarray(position, dtype=float)  # world position of the key tops' centre
        self.id = p.loadURDF(_urdf_path(), basePosition=self.position.tolist(), useFixedBase=True,
                             physicsClientId=client)
        self.keys = list(range(NUM_KEYS))
        self.notes = notes()
        self.sounding = [False] * NUM_KEYS
        if dynamic:
            # free the default joint motors so that only our spring acts on the keys
            p.setJointMotorControlArray(self.id, self.keys, p.VELOCITY_CONTROL,
                                        forces=[0.0] * NUM_KEYS, physicsClientId=client)
            for k in self.keys:
                p.changeDynamics(self.id, k, jointLowerLimit=-TRAVEL, jointUpperLimit=0.0,
                                 physicsClientId=client)

    def positions(self) -> np.ndarray:
        states = p.getJointStates(self.id, self.keys, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def apply_springs(self) -> None:
        states = p.getJointStates(self.id, self.keys, physicsClientId=self.client)
        x = np.array([s[0] for s in states])
        v = np.array([s[1] for s in states])
        force = PRELOAD - STIFFNESS * x - DAMPING * v  # x <= 0 when pressed: pushes the key up
        p.setJointMotorControlArray(self.id, self.keys, p.TORQUE_CONTROL, forces=force.tolist(),
                                    physicsClientId=self.client)

    def detect(self, step: int) -> list[MidiEvent]:
        """Note-on / note-off events from the keys' state after a physics step."""
        events = []
        states = p.getJointStates(self.id, self.keys, physicsClientId=self.client)
        for k, (x, v, *_rest) in enumerate(states):
            depth = -x
            if not self.sounding[k] and depth > ON_FRACTION * TRAVEL:
                vel = int(np.clip(round(127 * max(-v, 0.0) / FULL_VELOCITY_SPEED), 1, 127))
                self.sounding[k] = True
                events.append(MidiEvent(step, "note_on", k, self.notes[k], vel))
            elif self.sounding[k] and depth < OFF_FRACTION * TRAVEL:
                self.sounding[k] = False
                events.append(MidiEvent(step, "note_off", k, self.notes[k], 0))
        return events

    def set_positions(self, x) -> None:
        """Mirror key positions (for the render client)."""
        for k, xk in zip(self.keys, x):
            p.resetJointState(self.id, k, float(xk), physicsClientId=self.client)
