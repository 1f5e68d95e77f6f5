"""Motor babbling commands (paper, 4.1): u_j(t) = a_j sin(pi w t), one sine per cycle.

Each cycle of cycle_length T s is one sine of each joint's velocity; a cycle starts and ends
at zero velocity, and the amplitudes are set afresh for every joint at the start of every
cycle.

- ``sine: full``, w = 2 / T: one full period per cycle. A joint goes out by up to
  2 a_j T / pi and comes back within the cycle.
- ``sine: half``, w = 1 / T: one half sine per cycle, which moves each joint one way by
  2 a_j T / pi.

How the amplitudes are set (``pattern``):

- ``random``: a_j ~ U(-u_max, u_max), the paper's formula. With a half sine, a random walk
  confined by the joint box.
- ``out_and_back``: what the real robot's recording shows (docs/simulation.md). Cycles
  alternate between going home and going out. Home is a posture given per joint as a
  fraction of its box (0 = its low limit, 1 = its high limit). An outward cycle sends each
  joint a share f ~ U(reach) of the way from home to the far end of its box; a joint whose
  home is inside the box goes to either end with even odds. The amplitude is the one that
  covers the distance in one cycle (a = D pi / (2 T) for a half sine), capped at u_max. The
  joints' positions at the cycle start set the distance, so a return makes up for any
  shortfall of the move before it. Needs ``sine: half``.
"""

from __future__ import annotations

import numpy as np

from pipeline.layout import JOINTS

SINES = {"full": 2.0, "half": 1.0}  # pi x this = the sine's phase advance over one cycle
PATTERNS = ("random", "out_and_back")


class Babbler:
    def __init__(self, u_max: float, cycle_length: float, rng: np.random.Generator, sine: str = "full",
                 pattern: str = "random", limits=None, home=None, reach=(0.5, 1.0)):
        if sine not in SINES:
            raise ValueError(f"sine must be one of {sorted(SINES)}, got {sine!r}")
        if pattern not in PATTERNS:
            raise ValueError(f"pattern must be one of {list(PATTERNS)}, got {pattern!r}")
        if pattern == "out_and_back":
            if sine != "half":
                raise ValueError("pattern out_and_back needs sine half (a full sine comes back by itself)")
            if limits is None or home is None:
                raise ValueError("pattern out_and_back needs the joint limits and the home fractions")
            limits = np.asarray(limits, dtype=float)
            self.home = limits[:, 0] + np.asarray(home, dtype=float) * (limits[:, 1] - limits[:, 0])
            self.limits = limits
            self.reach = (float(reach[0]), float(reach[1]))
        self.u_max = u_max
        self.cycle_length = cycle_length
        self.turns = SINES[sine]
        self.pattern = pattern
        self.rng = rng
        self.cycle = -1
        self.amplitudes = np.zeros(len(JOINTS))

    @classmethod
    def for_config(cls, cfg, rng: np.random.Generator) -> "Babbler":
        """The babbler a BabbleConfig describes."""
        limits = [cfg.joint_limits[j] for j in JOINTS]
        return cls(cfg.u_max, cfg.cycle_length, rng, cfg.sine, cfg.pattern, limits,
                   [cfg.home[j] for j in JOINTS], cfg.reach)

    def _targets(self, cycle: int) -> np.ndarray:
        """Where each joint is sent by ``cycle`` (deg): home on even cycles, out on odd ones.
        Both draws are made on every cycle, so the random stream depends on the seed only."""
        share = self.rng.uniform(*self.reach, len(JOINTS))
        side = self.rng.random(len(JOINTS)) < 0.5
        if cycle % 2 == 0:
            return self.home
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        span = hi - lo
        far = np.where(self.home - lo <= 1e-9 * span, hi, np.where(hi - self.home <= 1e-9 * span, lo,
                                                                  np.where(side, hi, lo)))
        return self.home + share * (far - self.home)

    def command(self, t: float, q=None) -> np.ndarray:
        """Velocity command (deg/s, JOINTS order) at time t (s); t must not go backwards.
        ``q``: the joints' positions now (deg), which ``out_and_back`` reads at a cycle start."""
        cycle = int(np.floor(t / self.cycle_length + 1e-9))
        while self.cycle < cycle:  # one draw per cycle, so the stream depends on the seed only
            self.cycle += 1
            if self.pattern == "random":
                self.amplitudes = self.rng.uniform(-self.u_max, self.u_max, len(JOINTS))
            else:
                if q is None:
                    raise ValueError("pattern out_and_back needs the joints' positions (q)")
                target = self._targets(self.cycle)
                distance = target - np.asarray(q, dtype=float)
                self.amplitudes = np.clip(distance * np.pi / (2.0 * self.cycle_length), -self.u_max, self.u_max)
        phase = (t - cycle * self.cycle_length) / self.cycle_length
        return self.amplitudes * np.sin(self.turns * np.pi * phase)


def clip_to_limits(u: np.ndarray, q: np.ndarray, limits: np.ndarray, dt: float,
                   speed_limit: float = np.inf):
    """Clip velocities (deg/s) so that one control period of dt s ends inside the limits.

    ``limits`` is len(JOINTS) x 2 (deg). A joint that contact or its own dynamics pushed past
    a limit is sent back towards it, no faster than ``speed_limit``. Returns the clipped
    command and a per-joint flag.
    """
    lo = np.clip((limits[:, 0] - q) / dt, -speed_limit, speed_limit)
    hi = np.clip((limits[:, 1] - q) / dt, -speed_limit, speed_limit)
    out = np.clip(u, lo, hi)
    return out, out != u
