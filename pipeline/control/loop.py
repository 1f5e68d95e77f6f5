"""The learned model in the online control loop (paper, 3.3), and the loop both controllers run.

At each sample the model gets the imitation case: the target as v_t, the robot's own tracked
v_{t-1} and encoder q_{t-1}, everything else missing (-2), normalised with the dataset's
normalisation. Its reconstructed motor commands are denormalised to deg/s and sent.

Which command: in a training pair y_k = (..., u_t = u_k, u_prev = u_{k-1}) the command u_k is
sent at t_k and drives the arm from t_k to t_{k+1} (pipeline/capture/record.py), so the
command that took the arm from q_{t-1}, v_{t-1} to v_t is u_prev; u_t is the one sent on
arrival. ``imitate.command`` picks u_prev, u_t or ramp (babbling's commands change inside a
sample: from u_prev at t-1 towards u_t at t, at control_rate). docs/imitation.md has the
measurement that chose the default.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline import layout
from pipeline.control.plant import Observation, Plant, in_image
from pipeline.errors import ParamError

# where each present block of the imitation input comes from
SOURCES = {"q_prev": "own q (encoders)", "v_prev": "own v (tracked)", "v_t": "the target"}


# what the forward case used to refine the command must hold, all of it known to the loop
FORWARD_SOURCES = {"q_prev": "own q (encoders)", "v_prev": "own v (tracked)", "p_prev": "own touch (skin)",
                   "s_prev": "the keys sounding", "u_prev": "the command tried"}


def forward_case(prm, refine: int):
    """The mask of the forward case (cases.previous_only) that refines the model's command, or
    None when ``imitate.refine`` is 0; a ParamError when it asks for what the loop cannot fill."""
    if not refine:
        return None
    case = prm.cases.get("previous_only")
    if case is None:
        raise ParamError("cases.previous_only", "missing: imitate.refine > 0 refines the command with it", prm.source)
    extra = [b for b in case.present if b not in FORWARD_SOURCES]
    if extra or "u_prev" not in case.present:
        raise ParamError("cases.previous_only.present", f"imitate.refine needs a forward case from "
                         f"{sorted(FORWARD_SOURCES)} holding u_prev, got {list(case.present)}", prm.source)
    return case.mask


def check_case(present, source: str = "params.yaml") -> None:
    extra = [b for b in present if b not in SOURCES]
    if extra:
        raise ParamError("cases.imitation.present", f"the control loop can fill only {sorted(SOURCES)}, "
                         f"not '{extra[0]}'", source)
    if "v_t" not in present:
        raise ParamError("cases.imitation.present", "must hold v_t: the target enters there", source)


class PostureMemory:
    """The babbling remembered by what the eyes saw: the training frames' encoder q (deg) and
    tracked v (px). ``recall(q, v)``: of the ``neighbours`` frames whose v is nearest v, the
    posture nearest q (q in units of Q_SCALE, v in units of V_SCALE): the babbled posture that
    saw the hand there, on the branch of the arm's redundancy the robot is on. (The arm's four
    joints place one hand point seen by two eyes: one joint direction changes q and not v.)

    With ``pressed`` (per frame, the MIDI note the robot's own hand held down: touch on and the
    note sounding, -1 otherwise), ``recall(q, v, note)`` searches only the frames that held that
    note: the babbled posture that saw the hand near the target *and* heard what the robot
    hears now. A note the babbling never pressed is a KeyError naming it (``notes`` lists them)."""

    Q_SCALE = 10.0  # deg
    V_SCALE = 4.0  # px

    def __init__(self, q_deg, v_px, neighbours: int = 30, pressed=None, fit: int = 0, ridge: float = 1.0):
        from scipy.spatial import cKDTree

        q, v = np.asarray(q_deg, float), np.asarray(v_px, float)
        ok = np.isfinite(q).all(1) & np.isfinite(v).all(1)
        if q.shape[1:] != (len(layout.JOINTS),) or v.shape[1:] != (4,) or not ok.any():
            raise ValueError(f"a posture memory needs N x {len(layout.JOINTS)} joints and N x 4 tracked px, "
                             f"got {q.shape} and {v.shape} with {int(ok.sum())} complete rows")
        if pressed is not None and np.shape(pressed) != (len(q),):
            raise ValueError(f"a posture memory's pressed notes need one per frame: {np.shape(pressed)} for {len(q)} frames")
        if int(fit) < 0 or float(ridge) < 0:
            raise ValueError(f"a posture memory's fit needs fit >= 0 frames and ridge >= 0, got {fit} and {ridge}")
        self.q, self.v = q[ok], v[ok]
        self.k = max(1, min(int(neighbours), len(self.q)))
        # fit > 1: the recalled posture is a local linear fit q(v) through the `fit` candidates of
        # lowest cost, evaluated at the target (ridge on the slope, in the scaled units); 0 or 1:
        # the single frame of lowest cost
        self.fit, self.ridge = int(fit), float(ridge)
        self.tree = cKDTree(self.v)
        self.by_note: dict[int, tuple] = {}  # note -> (its frames' q, their v, their tree, k)
        if pressed is not None:
            held = np.asarray(pressed, np.int64)[ok]
            for n in sorted(set(held[held >= 0].tolist())):
                sel = held == n
                self.by_note[int(n)] = (self.q[sel], self.v[sel], cKDTree(self.v[sel]),
                                        max(1, min(self.k, int(sel.sum()))))

    @property
    def notes(self) -> list[int]:
        return list(self.by_note)

    def recall(self, q_now, v_target, note: int = -1) -> np.ndarray:
        qs, vs, tree, k = self.q, self.v, self.tree, self.k
        if note >= 0:
            if note not in self.by_note:
                raise KeyError(f"MIDI note {note}: the babbling never held it down (held: {self.notes})")
            qs, vs, tree, k = self.by_note[note]
        v_target = np.asarray(v_target, float)
        d, i = tree.query(v_target, k=k)
        d, i = np.atleast_1d(d), np.atleast_1d(i)
        cand = qs[i]
        cost = np.sum(((cand - np.asarray(q_now, float)) / self.Q_SCALE) ** 2, axis=1) + (d / self.V_SCALE) ** 2
        if self.fit <= 1 or len(cand) < 2:
            return cand[int(np.argmin(cost))]
        # the local linear fit: q = a + B (v - v_target) through the lowest-cost candidates
        # (the robot's branch, near the target), a the recalled posture: it interpolates between
        # babbled frames and averages their tracking noise
        sel = np.argsort(cost)[:self.fit]
        x = np.hstack([np.ones((len(sel), 1)), (vs[i[sel]] - v_target) / self.V_SCALE])
        y = cand[sel] / self.Q_SCALE
        reg = self.ridge * np.diag([0.0] + [1.0] * (x.shape[1] - 1))
        beta = np.linalg.solve(x.T @ x + reg + 1e-9 * np.eye(x.shape[1]), x.T @ y)
        return beta[0] * self.Q_SCALE


class MemoryController:
    """A model-free reference: the arm sent in one sample to the babbled posture that saw the
    hand nearest the target (PostureMemory.recall), u = (q_mem - q) / T. What the babbling
    alone, remembered, does as a controller, beside the model."""

    name = "memory"

    def __init__(self, memory: PostureMemory, period: float):
        self.memory, self.period = memory, float(period)
        self.heard = -1

    def hear(self, note: int) -> None:
        """The note the robot hears struck in this step (-1: none): run_target, from the target;
        ignored when the memory keeps no notes."""
        self.heard = int(note) if self.memory.by_note else -1

    def plan(self, obs: Observation, v_target: np.ndarray, v_prev: np.ndarray):
        u = (self.memory.recall(obs.q, v_target, self.heard) - obs.q) / self.period
        return (lambda c, q: u), None, {"u_prev": u}


class ModelController:
    """The model's command for the sample: its inverse (the imitation case), optionally refined
    by its own forward model (``refine`` > 0 Gauss-Newton steps, ``forward_mask`` the
    previous_only case: q, v, p, s, u at t-1 -> v_t): the command whose predicted v_t is the
    target (internal-model control; docs/imitation.md "The piano"). ``senses() -> (touch,
    sound)`` gives the forward model's p_{t-1} and s_{t-1} (the plant's skin and keys)."""

    name = "model"
    REFINE_STEP = 0.5  # deg/s: the finite difference of the forward model's Jacobian in u
    REFINE_DAMPING = 1.0  # px^2 per (deg/s)^2: Levenberg-Marquardt damping of a refinement step

    def __init__(self, net, norm, mask: np.ndarray, command: str, controls: int, gain: float = 1.0,
                 refine: int = 0, forward_mask=None, senses=None, memory: PostureMemory | None = None,
                 prior: float = 0.0, start: str = "inverse", period: float = 0.25, press_prior: float | None = None,
                 bound: float | None = None, trust_std: float | None = None):
        self.net = net  # NumpyModel (frozen): N x 28 rows -> (mean, log_var)
        self.norm = norm
        self.mask = np.asarray(mask, bool)
        self.command = command
        self.controls = controls
        self.gain = float(gain)  # 1.0: the model's command as it is (imitate.command_gain)
        self.refine = int(refine)
        if self.refine and (forward_mask is None or senses is None):
            raise ValueError("refining the command needs the forward case's mask and the plant's senses")
        self.forward_mask = None if forward_mask is None else np.asarray(forward_mask, bool)
        self.senses = senses
        # the refinement's posture prior: prior (px^2 per deg^2) x |q + T u - memory.recall(q, target)|^2
        # beside the forward model's |v_t - target|^2; start: the Gauss-Newton start, the model's
        # inverse command or the remembered posture's (docs/imitation.md "The piano")
        if (prior > 0 or start == "memory") and memory is None:
            raise ValueError("a posture prior or a memory start needs the posture memory")
        self.memory, self.prior, self.start, self.period = memory, float(prior), start, float(period)
        self.press_prior = self.prior if press_prior is None else float(press_prior)  # its weight in a step that hears a note
        sl = layout.BLOCKS["u_prev"].slice
        # each refined command's box (deg/s): ``bound`` (the arm's speed limit, imitate.refine_bound: speed)
        # or, when None, the babbled command range (normalisation.json's u_prev channels: babbled)
        if bound is not None:
            self.u_range = (np.full(len(layout.JOINTS), -float(bound)), np.full(len(layout.JOINTS), float(bound)))
        elif norm is not None:
            self.u_range = (np.asarray(norm.lo, float)[sl], np.asarray(norm.hi, float)[sl])
        else:
            self.u_range = (np.full(len(layout.JOINTS), -np.inf), np.full(len(layout.JOINTS), np.inf))
        self.trust_std = None if trust_std is None else float(trust_std)
        self.last_input: np.ndarray | None = None
        self.heard = -1

    def hear(self, note: int) -> None:
        """The note the robot hears struck in this step (-1: none): the posture prior then pulls
        towards the babbled posture that held that note down (PostureMemory.recall); ignored
        when the memory keeps no notes (imitate.hear_notes: false)."""
        self.heard = int(note) if self.memory is not None and self.memory.by_note else -1

    def input_row(self, q_prev, v_prev, v_target) -> np.ndarray:
        phys = np.full(layout.DIM, np.nan)
        phys[layout.BLOCKS["q_prev"].slice] = q_prev
        phys[layout.BLOCKS["v_prev"].slice] = v_prev
        phys[layout.BLOCKS["v_t"].slice] = v_target
        with np.errstate(invalid="ignore"):
            row = layout.apply_mask(self.norm.normalise(phys), self.mask)
        if not np.all(np.isfinite(row)):
            bad = layout.CHANNELS[int(np.argmax(~np.isfinite(row)))]
            raise ValueError(f"model input channel {bad} is not finite")
        return row

    def commands(self, q_prev, v_prev, v_target) -> dict[str, np.ndarray]:
        row = self.input_row(q_prev, v_prev, v_target)
        self.last_input = row
        mean, _ = self.net(row[None])
        out = self.norm.denormalise(mean[0])
        return {"u_prev": out[layout.BLOCKS["u_prev"].slice], "u_t": out[layout.BLOCKS["u_t"].slice]}

    def forward(self, q_prev, v_prev, u_prev: np.ndarray, with_std: bool = False):
        """The model's forward prediction of v_t (px) for each row of commands u_prev (N x 4);
        with ``with_std``, also its predicted std (px, N x 4)."""
        touch, sound = self.senses()
        u_prev = np.atleast_2d(np.asarray(u_prev, float))
        phys = np.full((len(u_prev), layout.DIM), np.nan)
        phys[:, layout.BLOCKS["q_prev"].slice] = q_prev
        phys[:, layout.BLOCKS["v_prev"].slice] = v_prev
        phys[:, layout.BLOCKS["p_prev"].slice] = 1.0 if touch else -1.0
        phys[:, layout.BLOCKS["s_prev"].slice] = sound
        phys[:, layout.BLOCKS["u_prev"].slice] = u_prev
        with np.errstate(invalid="ignore"):
            rows = np.stack([layout.apply_mask(self.norm.normalise(r), self.forward_mask) for r in phys])
        mean, log_var = self.net(rows.astype(np.float32))
        sl = layout.BLOCKS["v_t"].slice
        v = self.norm.denormalise(mean)[:, sl]
        if not with_std:
            return v
        return v, np.exp(0.5 * np.asarray(log_var, float)[:, sl]) * np.asarray(self.norm.half_range, float)[sl]

    def refined(self, q_prev, v_prev, v_target, u: np.ndarray) -> np.ndarray:
        """``refine`` damped Gauss-Newton steps on u that bring the forward model's v_t onto
        the target (the Jacobian by finite differences of the model itself), under the posture
        prior when there is one, each step's command kept inside the babbled command range."""
        u = np.asarray(u, float).copy()
        eye = np.eye(len(u))
        q_mem = None
        if self.memory is not None and (self.prior > 0 or self.start == "memory"):
            q_mem = self.memory.recall(q_prev, v_target, self.heard)
            if self.start == "memory":
                u = (q_mem - q_prev) / self.period
        # press_prior in a step that hears a note, posture_prior elsewhere (docs/imitation.md "The heard notes")
        w = 0.0 if q_mem is None else (self.press_prior if self.heard >= 0 else self.prior)
        T = self.period
        for _ in range(self.refine):
            pred, std = self.forward(q_prev, v_prev, np.vstack([u, u + self.REFINE_STEP * eye]), with_std=True)
            jac = (pred[1:] - pred[0]).T / self.REFINE_STEP  # 4 px x 4 joints
            # the forward case's own doubt: where its predicted std (px, mean of the 4 axes) is over
            # trust_std, its term (and the damping of its step) weighs (trust_std / std)^2, and the
            # posture prior leads
            trust = 1.0 if self.trust_std is None else min(1.0, (self.trust_std / float(np.mean(std[0]))) ** 2)
            a = trust * (jac.T @ jac + self.REFINE_DAMPING * eye) + w * T * T * eye
            b = trust * (jac.T @ (v_target - pred[0]))
            if w:
                b = b + w * T * (q_mem - (q_prev + T * u))
            u = u + np.linalg.solve(a, b)
            # each step is cut to the box: the babbled range (where the forward case was trained)
            # or the arm's speed limit (what the plant executes; docs/imitation.md "The heard notes")
            u = np.clip(u, self.u_range[0], self.u_range[1])
        return u

    def plan(self, obs: Observation, v_target: np.ndarray, v_prev: np.ndarray):
        u = self.commands(obs.q, v_prev, v_target)
        if self.refine:
            u = {**u, "u_inverse": u["u_prev"], "u_prev": self.refined(obs.q, v_prev, v_target, u["u_prev"])}
        a, b, n = self.gain * u["u_prev"], self.gain * u["u_t"], self.controls
        if self.command == "u_prev":
            return (lambda c, q: a), None, u
        if self.command == "u_t":
            return (lambda c, q: b), None, u
        return (lambda c, q: a + (b - a) * c / n), None, u


@dataclass
class Run:
    target: str
    controller: str
    rows: list = field(default_factory=list)  # one dict per step
    notes: list = field(default_factory=list)  # (time, note, velocity) note-ons
    stopped: str | None = None  # why the run stopped early, if it did
    clipped: int = 0  # control updates saturated
    clipped_speed: int = 0  # ... of which by the speed limit (the rest by the joint box)
    lifted: int = 0  # steps aimed above a stalled hand (imitate.unpin), not at the target


class Unpin:
    """Lift before moving sideways (``imitate.unpin``): the loop's reflex for a hand pinned in
    contact. A joint is stalled when its command over the last sample asked more than
    ``STALL_DEG`` and it moved less than ``STALL_SHARE`` of that, while the skin touched: the
    hand is pressed against something (measured: against a key's side wall, under its top, at
    45-48 N, while the shoulder roll asked 8-14 deg a sample). If the hand is then lower in the
    images than the target (image y, mean of the eyes, by more than ``BELOW_PX``), the loop aims
    the controller at the hand's own x and the target's y, at least ``LIFT_PX`` above the hand,
    until the hand is free (the skin no longer touches), as high as the target, or ``MAX_STEPS``
    steps have passed: the arm clears what holds it before it goes on. Uses only what the robot
    senses (encoders, skin, its tracked hand), not its kinematics; the step is still scored
    against the target."""

    STALL_DEG = 2.0
    STALL_SHARE = 0.3
    BELOW_PX = 2.0
    LIFT_PX = 6.0
    MAX_STEPS = 10

    def __init__(self):
        self.left = 0  # lift steps left

    @classmethod
    def stalled(cls, asked_deg: np.ndarray, moved_deg: np.ndarray, touching: bool) -> bool:
        asked, moved = np.abs(np.asarray(asked_deg, float)), np.abs(np.asarray(moved_deg, float))
        return bool(touching and np.any((asked > cls.STALL_DEG) & (moved < cls.STALL_SHARE * asked)))

    def aim(self, v_now: np.ndarray, v_target: np.ndarray, stalled: bool, touching: bool = True) -> np.ndarray | None:
        """The lifted aim for this step, or None (aim at the target): lifting ends once the hand
        is free (no touch), as high as the target, or after MAX_STEPS."""
        below = float(np.mean(v_now[1::2] - v_target[1::2]))
        if stalled and below > self.BELOW_PX:
            self.left = self.MAX_STEPS
        if self.left <= 0 or below <= 0.0 or not touching:
            self.left = 0
            return None
        self.left -= 1
        aim = np.asarray(v_now, float).copy()
        aim[1::2] = np.minimum(v_target[1::2], v_now[1::2] - self.LIFT_PX)
        return aim


def hold(c, q):
    return np.zeros(len(layout.JOINTS))


def check_target(v_target: np.ndarray, cfg, reach=None) -> str | None:
    """Why a target step cannot be used (lost, out_of_image, out_of_reach), or None.
    ``reach(v) -> reason or None`` is the stereo check (cartesian.CartesianController.check)."""
    if not np.all(np.isfinite(v_target)):
        return "lost"
    if not in_image(v_target, cfg.image_margin):
        return "out_of_image"
    return reach(v_target) if reach is not None else None


def run_target(plant: Plant, controller, target, cfg, progress=None, reach=None, stream: str | None = None) -> Run:
    """Place the robot at the target's start, then track its v step by step.

    Step k (1..N): the controller gets the robot's state at k-1 and the target v_k, the arm
    moves for one sample, the eyes look: the executed v_k. A target step that is lost (NaN),
    leaves the image or (for the Cartesian controller) is out of reach is skipped: the arm
    holds still for that sample and the step is reported, never scored (the same checks for
    both controllers; the Cartesian one also skips a step whose IK residual is large); after
    ``cfg.max_skipped`` skipped steps in a row the run stops, with the reason. ``stream``
    names the run's tracker-noise stream (Plant.place).
    """
    out = Run(target.name, controller.name)
    obs = plant.place(target.start_q, stream)
    seen = obs.v.copy()  # the last tracked v per coordinate: the model's v_{t-1} while its hand is lost
    if not np.all(np.isfinite(seen)):
        out.stopped = "own hand not seen in the first images"
        return out
    in_a_row = 0
    unpin, stalled, touching = (Unpin() if getattr(cfg, "unpin", False) else None), False, False
    period = plant.controls * plant.dt_control
    for k in range(1, len(target.v)):
        vt = target.v[k]
        if hasattr(controller, "hear"):
            controller.hear(-1 if target.heard is None else int(target.heard[k]))
        reason = check_target(vt, cfg, reach)
        if reason is None:
            aim = None if unpin is None else unpin.aim(seen, vt, stalled, touching)
            out.lifted += aim is not None
            profile, reason, _ = controller.plan(obs, vt if aim is None else aim, seen)
        if reason is not None:
            profile = hold
            in_a_row += 1
        else:
            in_a_row = 0
        q_before = obs.q
        u, midi = plant.act(profile)
        obs = plant.observe()
        if unpin is not None:
            touching = plant.touching()
            stalled = Unpin.stalled(u * period, obs.q - q_before, touching)
        seen = np.where(np.isfinite(obs.v), obs.v, seen)
        status = f"skipped:{reason}" if reason else ("lost" if obs.any_lost else "ok")
        out.rows.append({"step": k, "time": obs.time, "target": vt.copy(), "v": obs.v.copy(),
                         "v_true": obs.v_true.copy(), "q": obs.q.copy(), "u": u.copy(), "status": status})
        out.notes.extend((t, ev.note, ev.velocity) for t, ev in midi if ev.kind == "note_on")
        if progress is not None:
            progress(1)
        if in_a_row >= cfg.max_skipped:
            out.stopped = f"{in_a_row} target steps skipped in a row (last: {reason}) at step {k}"
            break
    out.clipped = plant.clipped
    out.clipped_speed = plant.clipped_speed
    return out
