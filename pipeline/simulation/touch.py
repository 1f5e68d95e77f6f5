"""Virtual skin on the right hand: 60 taxels, as many as the iCub's hand skin patch.

Taxels are points on the hand mesh's surface (the palm and fingers; the wrist end is left
bare, as on the robot), picked by farthest-point sampling so that they cover it evenly. A
contact's normal force spreads over the taxels near it with a Gaussian fall-off; each
taxel's activation saturates at 1. As in the paper (4.1), the taxels are averaged and the
average thresholded to one binary touch signal.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from pipeline.simulation.robot import HAND_LINK, link_mesh

NUM_TAXELS = 60
SPREAD = 0.015  # m, Gaussian sigma of a contact's footprint on the skin
SATURATION = 1.0  # N on one taxel for activation 1
WRIST_CUT = -0.03  # m along the hand link's x; the fingers point to -x, the wrist is at 0


def hand_centre() -> np.ndarray:
    """Area-weighted centroid of the hand mesh (hand link frame): the tracked hand point."""
    verts, tris = link_mesh(HAND_LINK)
    tri = verts[tris]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return (tri.mean(axis=1) * area[:, None]).sum(axis=0) / area.sum()


def taxel_positions() -> np.ndarray:
    """NUM_TAXELS x 3 points on the hand's surface, in the hand link frame (deterministic)."""
    verts, tris = link_mesh(HAND_LINK)
    centroids = verts[tris].mean(axis=1)
    pts = np.vstack([verts, centroids])
    pts = pts[pts[:, 0] < WRIST_CUT]
    chosen = [int(np.argmin(pts[:, 0]))]  # start at the fingertips
    dist = np.linalg.norm(pts - pts[chosen[0]], axis=1)
    while len(chosen) < NUM_TAXELS:
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(pts - pts[nxt], axis=1))
    return pts[chosen]


class Skin:
    def __init__(self, client: int, robot, threshold: float):
        self.client = client
        self.robot = robot
        self.threshold = threshold
        self.taxels = taxel_positions()

    def read(self) -> dict:
        """Taxel activations (0-1), their mean, the binary touch and the raw contact totals."""
        contacts = p.getContactPoints(bodyA=self.robot.id, linkIndexA=self.robot.hand,
                                      physicsClientId=self.client)
        act = np.zeros(NUM_TAXELS)
        total = 0.0
        if contacts:
            pos, rot = self.robot.link_pose(self.robot.hand)
            for c in contacts:
                force = c[9]
                if force <= 0.0:
                    continue
                local = rot.T @ (np.array(c[5]) - pos)  # contact point on the hand
                d2 = np.sum((self.taxels - local) ** 2, axis=1)
                act += force * np.exp(-d2 / (2 * SPREAD**2))
                total += force
        act = np.minimum(act / SATURATION, 1.0)
        mean = float(act.mean())
        return {"taxels": act, "mean": mean, "touch": mean > self.threshold,
                "force": total, "contacts": len(contacts)}
