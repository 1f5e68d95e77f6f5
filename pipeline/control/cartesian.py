"""The Cartesian baseline (paper, 4.4): triangulate the target from the two eyes, solve
inverse kinematics for the four arm joints, move there with joint velocity control.

- Triangulation: ``cv2.triangulatePoints`` with each eye's 3x4 projection P = K [R^T | -R^T c]
  (R: the optical axes in world, c: the eye's position; pipeline.simulation.cameras). The
  calibration measures pixels from the image's edge (cx = 160 for 320 columns), the same
  convention as the tracker's outputs (pixel centres at i + 0.5), so tracked pixels go in as
  they are.
- The point placed is the hand centre (``View.hand_position``: the hand mesh's area-weighted
  centroid), the point the ground truth projects and the one the tracker's blob centroid
  approximates.
- IK: damped least squares on a finite-difference Jacobian of that point, in a kinematic
  copy of the arm (a render-only View client of its own), the joints projected into the
  babbling box (babble.joint_limits) at every iteration.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pybullet as p

from pipeline.simulation import cameras
from pipeline.simulation.scene import View


def projection(eye: cameras.Eye) -> np.ndarray:
    """3x4 pinhole projection of one eye, world -> px (edge convention)."""
    r = eye.rotation.T
    return cameras.intrinsics() @ np.hstack([r, (-r @ eye.position)[:, None]])


def triangulate(eyes: dict, v: np.ndarray) -> np.ndarray:
    """World point (m) from (x_L, y_L, x_R, y_R) px."""
    pl, pr = projection(eyes["left"]), projection(eyes["right"])
    x = cv2.triangulatePoints(pl, pr, np.array([[v[0]], [v[1]]], dtype=np.float64),
                              np.array([[v[2]], [v[3]]], dtype=np.float64))
    return (x[:3, 0] / x[3, 0]).astype(float)


def reproject(eyes: dict, point: np.ndarray) -> np.ndarray:
    return np.array([c for eye in ("left", "right") for c in eyes[eye].project(point)[:2]])


class Kinematics:
    """Forward kinematics of the hand centre in a client of its own (never the physics one)."""

    def __init__(self, config, limits_deg: np.ndarray):
        self.view = View(config)
        self.arm = self.view.robot.arm
        self.limits = np.radians(np.asarray(limits_deg, dtype=float))
        self.shoulder = self._joint_origin(self.arm[0])
        self.reach = self._reach()

    def _joint_origin(self, joint: int) -> np.ndarray:
        info = p.getLinkState(self.view.robot.id, joint, computeForwardKinematics=True,
                              physicsClientId=self.view.client)
        return np.asarray(info[4])

    def hand(self, q_rad) -> np.ndarray:
        for idx, q in zip(self.arm, q_rad):
            p.resetJointState(self.view.robot.id, idx, float(q), physicsClientId=self.view.client)
        return self.view.hand_position()

    def _reach(self) -> float:
        """Farthest the hand centre gets from the shoulder over a grid of the joint box."""
        grid = [np.linspace(lo, hi, 5) for lo, hi in self.limits]
        return max(float(np.linalg.norm(self.hand(q) - self.shoulder)) for q in itertools.product(*grid))

    def solve(self, target: np.ndarray, q0_deg, iterations: int, damping: float, eps: float = 1e-4):
        """Joint angles (deg) that place the hand centre at ``target`` (m), and the residual (m)."""
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        q = np.clip(np.radians(np.asarray(q0_deg, dtype=float)), lo, hi)
        x = self.hand(q)
        for _ in range(iterations):
            err = target - x
            if np.linalg.norm(err) < 1e-4:
                break
            jac = np.empty((3, len(q)))
            for j in range(len(q)):
                dq = np.zeros(len(q))
                dq[j] = eps
                jac[:, j] = (self.hand(q + dq) - x) / eps
            step = jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(3), err)
            q = np.clip(q + step, lo, hi)
            x = self.hand(q)
        return np.degrees(q), float(np.linalg.norm(target - x))

    def close(self) -> None:
        self.view.close()


class CartesianController:
    """Each sample: target px -> 3D point -> IK -> joint velocities that reach it by the
    sample's end (recomputed at every control update from the measured joints)."""

    name = "cartesian"

    def __init__(self, kin: Kinematics, eyes: dict, cfg, sample_period: float, dt_control: float):
        self.kin, self.eyes, self.cfg = kin, eyes, cfg
        self.period, self.dt = sample_period, dt_control

    def reach(self, v_target: np.ndarray) -> str | None:
        return self.check(v_target)[0]

    def check(self, v_target: np.ndarray) -> tuple[str | None, dict]:
        """None if the triangulated target is within the arm's reach (distance from the
        shoulder), else the reason; and what was computed."""
        point = triangulate(self.eyes, v_target)
        dist = float(np.linalg.norm(point - self.kin.shoulder))
        info = {"point": point, "distance": dist}
        if not np.all(np.isfinite(point)) or dist > self.kin.reach + self.cfg.reach_margin:
            return "out_of_reach", info
        return None, info

    def plan(self, obs, v_target: np.ndarray, v_prev=None):
        """(command profile, None, info) for the sample, or (None, reason, info). The robot's
        own v (v_prev) is not used: the controller trusts its kinematics and encoders."""
        reason, info = self.check(v_target)
        if reason:
            return None, reason, info
        q_goal, residual = self.kin.solve(info["point"], obs.q, self.cfg.ik_iterations, self.cfg.ik_damping)
        info.update(q_goal=q_goal, residual=residual)
        if residual > self.cfg.ik_tolerance:
            return None, "ik_residual", info
        controls = round(self.period / self.dt)

        def profile(c, q_now):
            remaining = (controls - c) * self.dt
            return (q_goal - q_now) / remaining

        return profile, None, info
