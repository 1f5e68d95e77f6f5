"""`record <kind>`: one rerun recording (.rrd) with its default blueprint.

    python -m pipeline record reconstruction --test data/processed/test.parquet --model models/mvae.pt \
        --normalisation data/processed/normalisation.json --out reports/recordings/reconstruction.rrd
    python -m pipeline record prediction --one-step reports/predictions/one_step.parquet \
        --multi-step reports/predictions/multi_step.parquet --out reports/recordings/prediction.rrd
    python -m pipeline record imitation --trajectories reports/imitation/trajectories.parquet \
        --notes reports/imitation/notes.parquet --mcap data/raw/babbling.mcap --frames data/processed/frames.parquet \
        --out reports/recordings/imitation.rrd
    python -m pipeline record tracking --mcap data/raw/babbling.mcap --frames data/processed/frames.parquet \
        --out reports/recordings/tracking.rrd
"""

from __future__ import annotations

import logging
import time

from pipeline import params as P
from pipeline.report import inputs as I
from pipeline.report.config import from_params

log = logging.getLogger(__name__)
KINDS = ("reconstruction", "prediction", "imitation", "tracking")


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="kind", metavar="kind", required=True)
    for kind in KINDS:
        p = sub.add_parser(kind, help=f"write {kind}.rrd")
        p.add_argument("--params", default="params.yaml", help="params file (report:, cases:)")
        p.add_argument("--out", default=f"reports/recordings/{kind}.rrd", help="the .rrd to write")
        if kind == "reconstruction":
            p.add_argument("--test", default="data/processed/test.parquet", help="complete test table")
            p.add_argument("--model", default="models/mvae/seed_0.pt", help="checkpoint")
            p.add_argument("--normalisation", default="data/processed/normalisation.json", help="normalisation.json of the dataset")
        elif kind == "prediction":
            p.add_argument("--one-step", default="reports/predictions/one_step.parquet", help="one-step predictions of `predict`")
            p.add_argument("--multi-step", default="reports/predictions/multi_step.parquet", help="multi-step rollouts of `predict`")
        elif kind == "imitation":
            p.add_argument("--trajectories", default="reports/imitation/trajectories.parquet", help="executed trajectories of `imitate`")
            p.add_argument("--notes", default="reports/imitation/notes.parquet", help="'' for none")
            p.add_argument("--mcap", default="data/raw/babbling.mcap",
                           help="the babbling capture: the eye views' images (the frame nearest in joint angles to "
                                "each step of the model's run); '' for blank eye views")
            p.add_argument("--frames", default="data/processed/frames.parquet",
                           help="the babbling's frames (sample, q, v_true): which frame is nearest")
        else:
            p.add_argument("--mcap", default="data/raw/babbling.mcap", help="the babbling capture (images)")
            p.add_argument("--frames", default="data/processed/frames.parquet", help="frames of `track` (tracked points)")


def run(args) -> int:
    from pipeline.report import recordings as RC

    raw = P.load_yaml(args.params)
    cfg = from_params(raw, args.params)
    log.info("record %s: params %s", args.kind, cfg)
    t0 = time.perf_counter()
    if args.kind == "reconstruction":
        from pipeline.dataset import tables
        from pipeline.dataset.normalisation import Normalisation
        from pipeline.models import check_model_params, load_checkpoint

        prm = P.load(args.params, check_model_params)
        rows, samples, _ = tables.read_complete(args.test)
        model, _ = load_checkpoint(args.model)
        masks = {c: prm.case_masks[c] for c in cfg.reconstruction_cases}
        norm = Normalisation.load(args.normalisation)
        rid = RC.recording_id(args.kind, {"test": args.test, "model": args.model, "normalisation": args.normalisation},
                              {c: m.tolist() for c, m in masks.items()})
        out = RC.write_reconstruction(args.out, model, rows, samples, masks, norm, rid)
    elif args.kind == "prediction":
        one, multi = I.prediction_one_step(args.one_step), I.prediction_multi_step(args.multi_step)
        rid = RC.recording_id(args.kind, {"one_step": args.one_step, "multi_step": args.multi_step},
                              {"multi_step_every": cfg.multi_step_every})
        out = RC.write_prediction(args.out, one, multi, rid, cfg.multi_step_every)
    elif args.kind == "imitation":
        notes = I.notes(args.notes) if args.notes else None
        traj = I.imitation(args.trajectories)
        backgrounds = (RC.babbling_backgrounds(traj, RC.background_frames(args.frames), args.mcap, cfg.jpeg_quality, args.frames)
                       if args.mcap else None)
        rid = RC.recording_id(args.kind, {"trajectories": args.trajectories, "notes": args.notes or None,
                                          "mcap": args.mcap or None, "frames": args.frames if args.mcap else None},
                              {"arm_links": cfg.arm_links, "meshes": cfg.meshes, "jpeg_quality": cfg.jpeg_quality})
        out = RC.write_imitation(args.out, traj, notes, cfg.arm_links, rid, cfg.meshes, backgrounds)
    else:
        frames = I.frames(args.frames)
        rid = RC.recording_id(args.kind, {"mcap": args.mcap, "frames": args.frames},
                              {"tracking_samples": cfg.tracking_samples, "jpeg_quality": cfg.jpeg_quality})
        out = RC.write_tracking(args.out, args.mcap, frames, cfg.tracking_samples, rid, cfg.jpeg_quality,
                                frames_path=args.frames)
    seconds = time.perf_counter() - t0
    print(f"wrote {out['path']}: {out['bytes'] / 1e6:.2f} MB in {seconds:.1f} s "
          f"(application id {RC.application_id(args.kind)}, recording id {out['recording_id']})")
    return 0
