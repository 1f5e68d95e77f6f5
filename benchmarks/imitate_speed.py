"""Where a control step of the imitate stage spends its time.

    .venv/bin/python benchmarks/imitate_speed.py [--steps 100] [--model models/mvae.pt]

One step = the eyes render (2 x View.look), the trackers measure, the controller plans
(the model's frozen forward pass, or the Cartesian triangulation + IK), and the physics runs
one sample (10 control updates x 6 physics steps). Times each part over ``steps`` steps of a
held target near the start pose, and prints ms per step ("of which render": the two eyes'
images alone, part of "observe").
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from pipeline import layout
from pipeline.capture.config import from_dict
from pipeline.capture.record import scene_config
from pipeline.control.cartesian import CartesianController, Kinematics
from pipeline.control.config import ImitateConfig
from pipeline.control.loop import ModelController
from pipeline.control.plant import Plant
from pipeline.dataset.normalisation import Normalisation
from pipeline.models import load_checkpoint
from pipeline.models.inference import NumpyModel
from pipeline.perception.config import TrackConfig
from pipeline.simulation.cameras import EYES

START = np.array([-35.0, 35.0, 0.0, 50.0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--model", default="models/mvae.pt")
    ap.add_argument("--normalisation", default="data/processed/normalisation.json")
    args = ap.parse_args()
    torch.set_num_threads(1)
    babble = from_dict({"seed": 0})
    plant = Plant(babble, TrackConfig())
    kin = Kinematics(scene_config(babble), plant.limits)
    cfg = ImitateConfig()
    model, _ = load_checkpoint(args.model)
    ctrl = ModelController(NumpyModel(model, frozen=True), Normalisation.load(args.normalisation),
                           layout.mask_of(["q_prev", "v_t", "v_prev"]), "u_prev", plant.controls)
    cart = CartesianController(kin, plant.eyes, cfg, 1 / babble.sample_rate, plant.dt_control)
    goal = plant.place(START + np.array([-6.0, 4.0, 6.0, 10.0])).v
    for name, c in (("model", ctrl), ("cartesian", cart)):
        t = {"plan": 0.0, "physics": 0.0, "observe": 0.0, "of which render": 0.0}
        obs = plant.place(START)
        for _ in range(args.steps):
            t0 = time.perf_counter()
            profile, _, _ = c.plan(obs, goal, obs.v)
            t1 = time.perf_counter()
            plant.act(profile)
            t2 = time.perf_counter()
            obs = plant.observe()  # render both eyes, track, read the encoders and the ground truth
            t3 = time.perf_counter()
            for e in EYES:  # the renders again, on their own (the state is unchanged)
                plant.view.look(e)
            t4 = time.perf_counter()
            t["plan"] += t1 - t0
            t["physics"] += t2 - t1
            t["observe"] += t3 - t2
            t["of which render"] += t4 - t3
        total = t["plan"] + t["physics"] + t["observe"]
        print(f"{name:9s} ms/step: " + ", ".join(f"{k} {1000 * v / args.steps:.2f}" for k, v in t.items())
              + f"; total {1000 * total / args.steps:.1f} ({args.steps / total:.1f} steps/s)")
    kin.close()
    plant.close()


if __name__ == "__main__":
    main()
