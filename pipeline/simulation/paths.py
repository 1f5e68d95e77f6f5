"""Hand paths of the other agents: minimum-jerk waypoints, sums of sines, reaches between
the robot's own babbled hand positions. Every random draw is the caller's generator's, in
the order of the code below (the same seed gives the same path)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.simulation.human_body import FINGER_PITCH_DEG, playing_rotation


def min_jerk(s: np.ndarray | float):
    """The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s ** 2)


class Waypoints:
    """A piecewise minimum-jerk path through (time, point) pairs, at rest at every one."""

    def __init__(self, times, points):
        self.times = np.asarray(times, dtype=float)
        self.points = np.asarray(points, dtype=float)
        if len(self.times) < 1 or np.any(np.diff(self.times) < 0):
            raise ValueError("waypoint times must be non-decreasing")

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> np.ndarray:
        if t <= self.times[0]:
            return self.points[0].copy()
        if t >= self.times[-1]:
            return self.points[-1].copy()
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        t0, t1 = self.times[i], self.times[i + 1]
        b = float(min_jerk((t - t0) / (t1 - t0))) if t1 > t0 else 1.0
        return self.points[i] + b * (self.points[i + 1] - self.points[i])



class FreePath:
    """A smooth, human-like hand path: per axis a sum of sines of random frequency and phase,
    scaled so that its largest excursion is the axis' amplitude; the hand turns likewise.
    ``cfg``: the free-moving hand's params (pipeline/capture/agents/free_motion.py)."""

    def __init__(self, cfg, rng: np.random.Generator):
        self.cfg = cfg
        k = cfg.components
        self.freq = rng.uniform(cfg.min_frequency, cfg.max_frequency, size=(6, k))
        self.phase = rng.uniform(0, 2 * math.pi, size=(6, k))
        weight = rng.uniform(0.5, 1.0, size=(6, k))
        self.weight = weight / weight.sum(axis=1, keepdims=True)  # |sum| <= 1 on every axis
        self.scale = np.array([*cfg.amplitude, *cfg.turn_deg], dtype=float)

    def _signal(self, t: float) -> np.ndarray:
        return self.scale * (self.weight * np.sin(2 * math.pi * self.freq * t + self.phase)).sum(axis=1)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(hand centre, world; hand rotation) at time t."""
        s = self._signal(t)
        rot = playing_rotation(FINGER_PITCH_DEG + s[4], s[3], s[5])
        centre = np.asarray(self.cfg.centre, dtype=float) + s[:3]
        return centre, rot


class WorkspacePath:
    """A person's hand reaching from place to place within the robot's reach: waypoints drawn
    (from the seed) among the robot's own babbled hand positions (``points``, world m), each
    ``reach_distance`` from the last, with every point of the straight move between them within
    ``workspace_tolerance`` of a babbled position (else the nearest-to-tolerance of 40 draws),
    joined by minimum-jerk moves at ``reach_speed`` on average, with a pause at each; the hand
    turns as FreePath's (sines about the playing orientation)."""

    TRIES = 40
    CHECKS = 9  # points checked along a move

    def __init__(self, cfg, rng: np.random.Generator, points):
        from scipy.spatial import cKDTree

        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(pts) < 2:
            raise ValueError("the workspace path needs at least two babbled hand positions")
        self.cfg, self.points = cfg, pts
        tree = cKDTree(pts)
        lo, hi = cfg.reach_distance
        s = np.linspace(0.0, 1.0, self.CHECKS)[:, None]
        cur = pts[rng.integers(len(pts))]
        times, way, t = [0.0], [cur], 0.0
        while t < cfg.duration:
            best, best_gap = None, np.inf
            for _ in range(self.TRIES):
                cand = pts[rng.integers(len(pts))]
                d = float(np.linalg.norm(cand - cur))
                if not lo <= d <= hi:
                    continue
                gap = float(tree.query(cur + s * (cand - cur))[0].max())
                if gap < best_gap:
                    best, best_gap = cand, gap
                if gap <= cfg.workspace_tolerance:
                    break
            if best is None:  # nothing at that distance among the draws: the farthest-within-max neighbour
                near = tree.query_ball_point(cur, hi)
                best = pts[near[int(rng.integers(len(near)))]] if near else pts[rng.integers(len(pts))]
            d = float(np.linalg.norm(best - cur))
            t += max(d / cfg.reach_speed, 0.5)
            times.append(t)
            way.append(best)
            pause = float(rng.uniform(*cfg.pause))
            if pause > 0:
                t += pause
                times.append(t)
                way.append(best)
            cur = best
        self.way = Waypoints(times, way)
        k = cfg.components
        self.freq = rng.uniform(cfg.min_frequency, cfg.max_frequency, size=(3, k))
        self.phase = rng.uniform(0, 2 * math.pi, size=(3, k))
        weight = rng.uniform(0.5, 1.0, size=(3, k))
        self.weight = weight / weight.sum(axis=1, keepdims=True)
        self.turn = np.asarray(cfg.turn_deg, dtype=float)

    def distance_to_workspace(self, times) -> np.ndarray:
        """m from the path's points at ``times`` to the nearest babbled hand position."""
        from scipy.spatial import cKDTree

        return cKDTree(self.points).query(np.array([self.way.at(float(t)) for t in times]))[0]

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        a = self.turn * (self.weight * np.sin(2 * math.pi * self.freq * t + self.phase)).sum(axis=1)
        return self.way.at(t), playing_rotation(FINGER_PITCH_DEG + a[1], a[0], a[2])

