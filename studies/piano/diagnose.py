"""Why the model misses the piano's notes: the piano loop's error decomposed per step.

A research script (not a stage): builds the imitate stage's rig (pipeline/control/imitate.py
configure / load / rig), runs only the piano_human target with one controller, and records
per step what each part of the loop did:

(a) the target's v against the babbled range (normalisation.json's v channels);
(b) the command's saturation (speed limit, joint box) per control update, and what the target
    asks: the joint speed the hand-centre IK's goal needs (|q_goal - q| / period) and whether
    it lies outside the joint box (IK with the box widened to the URDF's limits);
(c) the model's inverse: its command against the oracle's (the hand-centre IK of the
    triangulated target from the same state), compared as the next-step v each gives by
    forward kinematics;
(d) the tracker in the loop: tracked against true v;
(e) key contact: per demonstrated note-on, the deepest each key went in a window around it
    (physics: Piano.positions), against ON_FRACTION of the travel, and which key the hand was over.

The executed error telescopes exactly into parts (per step, px, 4 axes):
  v_tracked - target = (v_tracked - v_true)            tracker
                     + (v_true - v_kin(q_clipped))      plant: dynamics, contact (the keys stop the hand)
                     + (v_kin(q_clipped) - v_kin(q_raw)) saturation (speed, joint box)
                     + (v_kin(q_raw) - v_oracle)         the inverse: model's command vs oracle's
                     + (v_oracle - target)               what the box-bound oracle cannot reach
with q_raw = q + T u (the model's command integrated over the sample), q_clipped the same
through the loop's saturation, v_oracle the projection of the hand centre at the IK goal.

    python studies/piano/diagnose.py --controller model --out /tmp/piano/diag_model.npz
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pybullet as p

from pipeline import layout
from pipeline.capture.babbling import clip_to_limits
from pipeline.control import imitate as I
from pipeline.control import scoring
from pipeline.control.cartesian import reproject, triangulate
from pipeline.control.loop import check_target, hold
from pipeline.simulation import piano as PZ
from pipeline.simulation.robot import urdf_arm_limits_deg


def stage_args(a) -> SimpleNamespace:
    return SimpleNamespace(params=a.params, model=a.model, normalisation=a.normalisation, frames=a.frames,
                           test=a.test, others=a.others, metrics=None, out_dir=None)


class Recorder:
    """Wraps the physics scene's step: key depths, contacts of the robot with each key."""

    def __init__(self, scene):
        self.scene = scene
        self.inner = scene.step
        self.t, self.depth, self.contact = [], [], []
        scene.step = self.step

    def step(self):
        ev = self.inner()
        s = self.scene
        self.t.append(s.time)
        self.depth.append(-s.piano.positions())
        touched = np.zeros(PZ.NUM_KEYS, bool)
        for c in p.getContactPoints(bodyA=s.robot.id, bodyB=s.piano.id, physicsClientId=s.physics):
            if c[4] >= 0:
                touched[c[4]] = True
        self.contact.append(touched)
        return ev


def px_ik(kin, eyes, v_target, q0_deg, iterations=30, damping=1.0, eps=1e-4):
    """Joint angles (deg) in the box whose hand-centre projection is nearest the target in the
    images (px, all four axes: damped least squares on the 4 x 4 image Jacobian): what the joint
    box lets any controller reach of this target, whatever its 3D point."""
    lo, hi = kin.limits[:, 0], kin.limits[:, 1]
    f = lambda q: reproject(eyes, kin.hand(q))  # noqa: E731
    q = np.clip(np.radians(np.asarray(q0_deg, float)), lo, hi)
    x = f(q)
    for _ in range(iterations):
        err = v_target - x
        if np.linalg.norm(err) < 0.05:
            break
        jac = np.empty((4, len(q)))
        for j in range(len(q)):
            dq = np.zeros(len(q))
            dq[j] = eps
            jac[:, j] = (f(q + dq) - x) / eps
        step = np.linalg.solve(jac.T @ jac + damping * np.eye(len(q)), jac.T @ err)
        q_new = np.clip(q + step, lo, hi)
        x_new = f(q_new)
        if np.linalg.norm(v_target - x_new) > np.linalg.norm(err):
            damping *= 4
            continue
        q, x, damping = q_new, x_new, max(damping / 2, 1e-3)
    return np.degrees(q)


class Feed:
    """The model fed another target than the current one (the loop-only hypotheses):
    next: the demonstration's own next target v_{k+1} (an upper bound of a perfect prediction);
    integral: v_k plus the last step's executed error (a visual servo's integral on the target)."""

    def __init__(self, ctl, target_v, how):
        self.ctl, self.v, self.how = ctl, np.asarray(target_v), how
        self.name, self.gain = ctl.name, getattr(ctl, "gain", 1.0)
        self.acc = np.zeros(4)
        self.last = None

    def plan(self, obs, vt, seen):
        k = int(np.nonzero((self.v == vt).all(1))[0][0])
        if self.how == "next":
            fed = self.v[min(k + 1, len(self.v) - 1)]
        elif self.how == "integral":
            if self.last is not None:
                self.acc += self.last - obs.v
            fed = vt + self.acc
        else:
            raise ValueError(self.how)
        self.last = vt.copy()
        return self.ctl.plan(obs, fed, seen)


class Refine:
    """The model's inverse refined by its own forward model (internal-model control): the
    imitation case gives u; the previous_only case (q, v, touch, sound, u at t-1 -> v_t)
    predicts where u takes the hand; Gauss-Newton steps on u (finite-difference Jacobian of
    the model's forward prediction) bring the predicted v_t onto the target. Gain 1.0: the
    command sent is the one the model predicts reaches the target."""

    def __init__(self, ctl, plant, forward_mask, iterations=3, damping=1.0, box=False):
        self.ctl, self.plant, self.mask = ctl, plant, np.asarray(forward_mask, bool)
        self.box = plant.limits if box else None
        self.period = plant.controls * plant.dt_control
        self.name, self.gain = ctl.name, ctl.gain
        self.iterations, self.damping = iterations, damping

    def forward(self, q, v, u):
        phys = np.full((len(u), layout.DIM), np.nan)
        skin = self.plant.scene.skin.read()
        sound = [n for n, on in zip(self.plant.scene.piano.notes, self.plant.scene.piano.sounding) if on]
        phys[:, layout.BLOCKS["q_prev"].slice] = q
        phys[:, layout.BLOCKS["v_prev"].slice] = v
        phys[:, layout.BLOCKS["p_prev"].slice] = 1.0 if skin["touch"] else -1.0
        phys[:, layout.BLOCKS["s_prev"].slice] = (max(sound) / 76.0) if sound else -1.0
        phys[:, layout.BLOCKS["u_prev"].slice] = u
        with np.errstate(invalid="ignore"):
            rows = np.stack([layout.apply_mask(self.ctl.norm.normalise(r), self.mask) for r in phys])
        mean, _ = self.ctl.net(rows.astype(np.float32))
        return self.ctl.norm.denormalise(mean)[:, layout.BLOCKS["v_t"].slice]

    def plan(self, obs, vt, seen):
        profile, reason, info = self.ctl.plan(obs, vt, seen)
        u = np.array(info["u_prev"], float)
        eps = 0.5  # deg/s
        for _ in range(self.iterations):
            batch = np.vstack([u, u + eps * np.eye(len(u))])
            pred = self.forward(obs.q, seen, batch)
            jac = (pred[1:] - pred[0]).T / eps  # 4 px x 4 joints
            err = vt - pred[0]
            u = u + np.linalg.solve(jac.T @ jac + self.damping * np.eye(len(u)), jac.T @ err)
            if self.box is not None:  # the command that ends the sample inside the joint box
                u = np.clip(u, (self.box[:, 0] - obs.q) / self.period, (self.box[:, 1] - obs.q) / self.period)
        info = dict(info, u_prev=u, u_inverse=np.array(info["u_prev"], float))
        return (lambda c, q: u), None, info


def run(a, controller_name: str, plan_wrap=None, repetitions: int = 1, runs_offset: int = 0):
    args = stage_args(a)
    s = I.configure(args)
    cfg = s.cfg
    inp = I.load(args, s)
    r = I.rig(args, s, inp)
    plant, kin = r.plant, r.kin
    make = dict(r.controllers)[controller_name]
    oracle = next(c for c in [r.cart, *r.refs] if c.point == "hand_centre")
    half = inp.norm.half_range[layout.BLOCKS["v_t"].slice]
    vmin = inp.norm.lo[layout.BLOCKS["v_t"].slice]
    vmax = inp.norm.hi[layout.BLOCKS["v_t"].slice]
    urdf = urdf_arm_limits_deg()
    wide = np.radians(np.array([urdf[j] for j in layout.JOINTS], float))
    box = kin.limits.copy()
    T = 1.0 / s.babble.sample_rate
    tgt = inp.piano
    rec = Recorder(plant.scene)
    out = []
    plant.runs += runs_offset
    try:
        for rep in range(repetitions):
            rec.t.clear(); rec.depth.clear(); rec.contact.clear()
            ctl = make()
            if plan_wrap is not None:
                ctl = plan_wrap(ctl, r, inp, s)
            if getattr(a, "feed", "current") != "refine" and hasattr(ctl, "refine"):
                ctl.refine = 0  # the paper's loop, whatever params.yaml's imitate.refine
            if getattr(a, "feed", "current") == "refine" and a.box:  # the study's variant: projected into the box
                from pipeline import params as P
                from pipeline.models import check_model_params
                fmask = P.load(a.params, check_model_params).cases["previous_only"].mask
                ctl = Refine(ctl, plant, fmask, iterations=a.iterations, box=a.box)
            elif getattr(a, "feed", "current") == "refine":  # the pipeline's: imitate.refine
                from pipeline import params as P
                from pipeline.control.loop import forward_case
                from pipeline.models import check_model_params
                ctl.refine = a.iterations
                ctl.forward_mask = forward_case(P.load(a.params, check_model_params), a.iterations)
                ctl.senses = lambda: plant.senses(76)
            elif getattr(a, "feed", "current") != "current":
                ctl = Feed(ctl, tgt.v, a.feed)
            steps = []
            obs = plant.place(tgt.start_q)
            seen = obs.v.copy()
            notes = []
            for k in range(1, len(tgt.v)):
                vt = tgt.v[k]
                reason = check_target(vt, cfg, r.cart.reach)
                info = {}
                if reason is None:
                    profile, reason, info = ctl.plan(obs, vt, seen)
                if reason is not None:
                    profile = hold
                asked_log = []

                def logged(c, q, profile=profile):
                    u = np.asarray(profile(c, q), float)
                    asked_log.append((u.copy(), np.asarray(q, float).copy()))
                    return u

                # the oracle from the same state (kinematic copy only)
                point = triangulate(plant.eyes, vt)
                q_goal, res = kin.solve(point, obs.q, cfg.ik_iterations, cfg.ik_damping, point="hand_centre")
                kin.limits = wide
                q_free, res_free = kin.solve(point, obs.q, cfg.ik_iterations, cfg.ik_damping, point="hand_centre")
                kin.limits = box
                q_px = px_ik(kin, plant.eyes, vt, q_goal)
                u0 = None
                if isinstance(info, dict) and "u_prev" in info:
                    u0 = ctl.gain * info["u_prev"]
                q_before, v_before, vtrue_before = obs.q.copy(), obs.v.copy(), obs.v_true.copy()
                _, midi = plant.act(logged)
                obs = plant.observe()
                seen = np.where(np.isfinite(obs.v), obs.v, seen)
                notes += [(t, ev.note) for t, ev in midi if ev.kind == "note_on"]
                asked = np.array([u for u, _ in asked_log])
                qs = np.array([q for _, q in asked_log])
                sent = np.array([clip_to_limits(u, q, plant.limits, plant.dt_control, plant.speed_limit)[0]
                                 for u, q in zip(asked, qs)])
                if u0 is None:
                    u0 = asked[0]
                q_raw = q_before + T * u0
                # the loop's saturation, integrated kinematically
                q_c = q_before.copy()
                for _ in range(plant.controls):
                    uc, _ = clip_to_limits(np.clip(u0, -plant.speed_limit, plant.speed_limit), q_c, plant.limits,
                                           plant.dt_control, plant.speed_limit)
                    q_c = q_c + plant.dt_control * uc
                proj = lambda q: reproject(plant.eyes, kin.hand(np.radians(q)))  # noqa: E731
                steps.append(dict(
                    step=k, time=obs.time, target=vt.copy(), v=obs.v.copy(), v_true=obs.v_true.copy(),
                    q_before=q_before, v_before=v_before, vtrue_before=vtrue_before, q=obs.q.copy(),
                    hand=obs.hand.copy(), u_model=u0, asked=asked, sent=sent,
                    clipped_updates=int(np.any(np.abs(asked - sent) > 1e-9, axis=1).sum()),
                    speed_updates=int(np.any(np.abs(asked) > plant.speed_limit, axis=1).sum()),
                    q_raw=q_raw, q_clip=q_c, v_raw=proj(q_raw), v_clip=proj(q_c),
                    q_goal=q_goal, ik_res=res, v_oracle=proj(q_goal), q_free=q_free, ik_res_free=res_free,
                    v_free=proj(q_free), u_oracle=(q_goal - q_before) / T, point=point,
                    q_px=q_px, v_px=proj(q_px), v_epi=reproject(plant.eyes, point),
                    status=(f"skipped:{reason}" if reason else ("lost" if obs.any_lost else "ok"))))
            out.append(dict(steps=steps, notes=notes, key_t=np.array(rec.t) - plant.t0,
                            key_depth=np.array(rec.depth), key_contact=np.array(rec.contact)))
    finally:
        r.close()
    return out, dict(half=half, vmin=vmin, vmax=vmax, demo_notes=tgt.notes, target=tgt, box=np.degrees(box),
                     wide=np.degrees(wide), T=T, speed_limit=plant.speed_limit)


def decompose(steps, half) -> dict:
    ok = [st for st in steps if st["status"] == "ok"]
    g = lambda k: np.array([st[k] for st in ok])  # noqa: E731
    parts = {"tracker": g("v") - g("v_true"), "plant (dynamics, contact)": g("v_true") - g("v_clip"),
             "saturation": g("v_clip") - g("v_raw"), "inverse (model vs oracle)": g("v_raw") - g("v_px"),
             "unreachable in the box": g("v_px") - g("target")}
    total = g("v") - g("target")
    assert np.allclose(sum(parts.values()), total, atol=1e-6)
    ss = lambda d: float(np.sum((d / half) ** 2))  # noqa: E731
    return {"total_ss": ss(total), "mse_percent": float(np.mean((total / half) ** 2) / 4 * 100),
            "px_mean": float(layout.eye_px(total).mean()),
            "shares": {k: ss(v) / ss(total) for k, v in parts.items()},
            "part_px_rms": {k: float(np.sqrt(np.mean(layout.eye_px(v) ** 2))) for k, v in parts.items()},
            "steps": len(ok),
            "oracle_3d_px_mean": float(layout.eye_px(g("v_oracle") - g("target")).mean()),
            "oracle_px_px_mean": float(layout.eye_px(g("v_px") - g("target")).mean()),
            "epipolar_px_mean": float(layout.eye_px(g("v_epi") - g("target")).mean())}


def key_report(rep, demo_times, demo_notes, t0, window=(-0.75, 1.25)) -> list[dict]:
    kt, kd, kc = rep["key_t"], rep["key_depth"], rep["key_contact"]
    notes = PZ.notes()
    rows = []
    for t, n in zip(demo_times, demo_notes):
        tr = t - t0
        m = (kt >= tr + window[0]) & (kt <= tr + window[1])
        if not m.any():
            rows.append({"time": tr, "note": n, "depth": None})
            continue
        deepest = kd[m].max(0)
        k = notes.index(n)
        contact = kc[m].any(0)
        rows.append({"time": round(tr, 2), "note": n, "key": k, "depth_frac": round(float(deepest[k] / PZ.TRAVEL), 3),
                     "deepest_key": int(np.argmax(deepest)), "deepest_frac": round(float(deepest.max() / PZ.TRAVEL), 3),
                     "touched": [int(i) for i in np.nonzero(contact)[0]],
                     "sounded": bool(deepest[k] > PZ.ON_FRACTION * PZ.TRAVEL)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--model", default="models/mvae.pt")
    ap.add_argument("--normalisation", default="data/processed/normalisation.json")
    ap.add_argument("--frames", default="data/processed/frames.parquet")
    ap.add_argument("--test", default="data/processed/test.parquet")
    ap.add_argument("--others", default="data/processed/others/piano_human.parquet")
    ap.add_argument("--controller", default="model")
    ap.add_argument("--repetitions", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=3)
    ap.add_argument("--box", action="store_true")
    ap.add_argument("--feed", default="current", choices=["current", "next", "integral", "refine"])
    ap.add_argument("--out", default="/tmp/piano/diag.npz")
    a = ap.parse_args(argv)
    t = time.perf_counter()
    reps, ctx = run(a, a.controller, repetitions=a.repetitions)
    from pipeline.control.targets import read_observed
    _, meta = read_observed(a.others)
    demo = sorted(meta["notes"], key=lambda n: n["time"])
    t0 = float(ctx["target"].time[0])
    summary = []
    for rep in reps:
        d = decompose(rep["steps"], ctx["half"])
        d["notes"] = scoring.notes(ctx["demo_notes"], [n for _, n in rep["notes"]])
        d["keys"] = key_report(rep, [n["time"] for n in demo], [n["note"] for n in demo], t0)
        summary.append(d)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    np.save(a.out.replace(".npz", ".npy"), np.array([{"reps": reps, "ctx": {k: v for k, v in ctx.items() if k != "target"},
                                                      "target_v": ctx["target"].v, "target_time": ctx["target"].time,
                                                      "demo": demo, "summary": summary}], dtype=object))
    print(json.dumps(summary, indent=1, default=float))
    print(f"{time.perf_counter() - t:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
