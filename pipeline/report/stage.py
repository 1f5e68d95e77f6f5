"""`report`: the paper's figures (PNG) and the one-page report (reports/README.md).

    python -m pipeline report --params params.yaml --out reports/README.md --figures reports/figures

Reads every stage's metrics and tables (pipeline/report/inputs.py); a missing input leaves its
section "not available" with the reason. Numbers on the page are read from the files.
"""

from __future__ import annotations

import logging
import re
import time
from pathlib import Path

import numpy as np

from pipeline import params as P
from pipeline.errors import DataError
from pipeline.io import write_text
from pipeline.paper import TABLE3 as T3, TABLE3_UNITS as U
from pipeline.report import figures as FIG, inputs as I, page as PG, sources as SRC
from pipeline.report.config import from_params

log = logging.getLogger(__name__)

RECORDINGS = {
    "reconstruction": "every channel's true value, predicted mean and +/- one std, complete and vision-only input",
    "prediction": "one-step and multi-step prediction of the robot's own and the others' visual trajectories",
    "imitation": "executed vs target in both eyes, the arm in 3D (replayed joint angles), the keys played",
    "tracking": "camera frames with the tracked (green) and the true (red) hand position",
}


STUDY = "studies/icub2019"
STUDY_HOW = ("the real-data study is a second pipeline on the authors' recordings (not in the repository): "
             "`dvc repro studies/icub2019/dvc.yaml` writes `studies/icub2019/reports/metrics.json`, "
             "`bash studies/icub2019/comparison/run.sh` the comparison; then rerun `python -m pipeline report` "
             "(or `dvc repro -f report`)")


def add_arguments(parser) -> None:
    a = parser.add_argument
    a("--params", default="params.yaml", help="params file (report:, cases:)")
    a("--out", default="reports/README.md", help="the page to write")
    a("--figures", default="reports/figures", help="folder of the PNG figures")
    a("--test", default="data/processed/test.parquet", help="complete test table (the reconstruction figure)")
    a("--model", default="models/mvae.pt", help="checkpoint (the reconstruction figure)")
    a("--normalisation", default="data/processed/normalisation.json", help="normalisation.json of the dataset")
    a("--frames", default="data/processed/frames.parquet", help="the babbling's frames (the self-exploration figure)")
    a("--babbling", default="reports/metrics/babbling.json",
      help="the babbling's statistics beside the real robot's, with tolerance verdicts (the scale checks)")
    a("--reconstruction", default="reports/metrics/reconstruction.json", help="metrics of `evaluate`")
    a("--summary", default="reports/metrics/summary.json", help="the Table 3 cells (`summarise`)")
    a("--comparison", default="reports/metrics/comparison.json", help="JSON of `compare`")
    a("--comparison-params", default="data/comparison/params", help="the compared models' params (their epochs)")
    a("--tracking", default="reports/metrics/tracking.json", help="metrics of `track` on the babbling")
    a("--tracking-others", nargs="*", default=["reports/metrics/tracking_piano_human.json",
                                               "reports/metrics/tracking_free_motion.json"],
      help="the tracker's scores on the other agents' recordings (same schema as --tracking)")
    a("--prediction", default="reports/metrics/prediction.json", help="metrics of `predict`")
    a("--one-step", default="reports/predictions/one_step.parquet", help="one-step predictions of `predict`")
    a("--multi-step", default="reports/predictions/multi_step.parquet", help="multi-step rollouts of `predict`")
    a("--imitation", default="reports/metrics/imitation.json", help="metrics of `imitate`")
    a("--trajectories", default="reports/imitation/trajectories.parquet", help="executed trajectories of `imitate`")
    a("--notes", default="reports/imitation/notes.parquet", help="the notes the imitation runs played")
    a("--observed", default="data/processed/others/piano_human.parquet",
      help="the piano demonstration's observed table (its demonstrated notes and their times)")
    a("--dvclive", default="dvclive/seed_0", help="a dvclive folder (plots/metrics/...)")
    a("--recordings", default="reports/recordings", help="folder of the .rrd files (listed with their sizes)")
    a("--study-metrics", default=f"{STUDY}/reports/metrics.json", help="the real-data study's scores (optional)")
    a("--study-comparison", default=f"{STUDY}/reports/comparison.json", help="its comparison (optional)")


def _timed(times: dict, name: str, fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    times[name] = round(time.perf_counter() - t0, 2)
    log.info("%s: %.2f s", out, times[name])
    return out


def _from(page, path) -> str:
    return f"[`{page.rel(path)}`]({page.rel(path)})"


def _number(text: str) -> float | None:
    m = re.search(r"\d+(\.\d+)?", text or "")
    return float(m.group()) if m else None


def scale_lines(norm, babbling, babbling_path) -> list[str]:
    """Our data's ranges (normalisation.json) beside the ranges the paper's figures imply, and
    what babbling.json says of the scale: why most simulated verdicts are withheld."""
    from pipeline import layout

    rng = norm.hi - norm.lo
    out = []
    for sig, tag, unit in (("q", "q", "deg"), ("v", "v", "px"), ("u", "u", "deg/s")):
        cols = layout.BLOCKS[f"{sig}_t"].slice
        names = layout.SIGNALS[sig][0]
        per = ", ".join(f"{n} {r:.0f}" for n, r in zip(names, rng[cols]))
        # the paper: MSE% = 100 (e / R)^2 for an error e on a range R (rms ~ mean error)
        e = _number(T3["reconstruction_complete"][tag][1])
        mse = T3["reconstruction_complete"][tag][0]
        implied = f"about {e / (mse / 100) ** 0.5:.0f} {unit}" if e else "not given"
        out.append(f"| {sig} | {per} | {implied} |")
    lines = ["MSE% is relative to each channel's range (1 / range squared), so on a wider workspace the same "
             "MSE% is a larger error in degrees and pixels. Our ranges (from `normalisation.json`, max - min) beside "
             "the ranges the paper's own figures imply (its Table 2 text: "
             f"{U['q'][0][0]} % ~ {U['q'][0][1]} deg, {U['v'][0][0]} % ~ {U['v'][0][1]} px, "
             f"{U['u'][0][0]} % ~ {U['u'][0][1]} deg/s):", "", "| signal | ours, per channel | the paper's, implied |", "|---|---|---|",
             *out, ""]
    if babbling is None:
        lines.append(f"`{babbling_path}` (the babbling's statistics beside the robot's) is not written: no scale is "
                     "checked, so **no simulated MSE% is judged against the paper's**; the tables show both side by "
                     "side and say \"different scale\".")
    else:
        from pipeline.report import verdicts as VD

        checked = [VD.check(babbling, m, str(babbling_path)) for m in ("q", "v", "u", "p", "s")]
        lines.append("Scale checks from " + f"`{babbling_path}`: " + "; ".join(f"{c.modality}: {c.why}" for c in checked)
                     + ". A simulated cell is judged against the paper's only where every modality it is scored on "
                       "passes; elsewhere the tables say \"different scale\".")
        lines += ["", twin_table(babbling, babbling_path)]
    return lines + [""]


def twin_table(babbling: dict, path) -> str:
    """babbling.json's statistics beside the real robot's, with the verdicts (the twin check)."""
    from pipeline.capture.statistics import markdown

    try:
        table = markdown(babbling)
    except (KeyError, TypeError) as exc:  # verdicts without their values: the scale checks above still hold
        return f"`{path}` holds the verdicts but not the statistics' values (no {exc}): no table of the twin."
    out = babbling.get("out_of_tolerance") or []
    return (f"The babbling against the real robot's (`{path}`: v {babbling.get('v', 'see the file')}):\n\n"
            + table + "\n\n" + (f"Out of tolerance: {', '.join(out)} (docs/simulation.md says why)."
                                  if out else "Every statistic is within tolerance."))


def study_section(page, s, args) -> None:
    from pipeline.report import paper_tables as PT

    st, why = I.optional(args.study_metrics, I.metrics, "written by the real-data study")
    if st is None:
        page.missing(s, "The real-data study", f"{why}; {STUDY_HOW}")
        return
    s.links.append(Path(args.study_metrics))
    sets = I.get(st, args.study_metrics, "scores")
    main = "rows_100_1099" if "rows_100_1099" in sets else ("all" if "all" in sets else next(iter(sets)))
    s.body += ["The model trained on the authors' own babbling recordings (the paper's data) and scored on "
               + ("their sequential test file, rows 100-1099 (the paper's window)" if main == "rows_100_1099"
                  else f"the row set `{main}`") + f": like for like with the paper. From {_from(page, args.study_metrics)}:",
               "", *PT.study_scores(st, args.study_metrics, main), ""]
    for other in sets:
        if other not in (main, "validation"):
            s.body += [f"Row set `{other}`:", "", *PT.study_scores(st, args.study_metrics, other), ""]
    if "validation" in sets or "validation" in st:
        s.body += ["**The validation the study's defaults were chosen with** (the training file only; the test file "
                   "was not used to choose anything):", ""]
        if "validation" in sets:
            s.body += ["Pooled over the folds' trainings:", "", *PT.study_scores(st, args.study_metrics, "validation"), ""]
        s.body += PT.study_validation(st, args.study_metrics)
    if isinstance(st.get("prediction"), dict):
        s.body += ["Prediction of self on the authors' data:", "", *PT.study_prediction(st, args.study_metrics), ""]
    cmp_, why = I.optional(args.study_comparison, I.metrics, "written by the real-data comparison")
    if cmp_ is None:
        page.missing(s, "The real-data comparison (Table 4)", f"{why}; run `bash studies/icub2019/comparison/run.sh`")
    else:
        s.body += [f"**Table 4 on the authors' data** (every model trained as its recipe says), from "
                   f"{_from(page, args.study_comparison)}:", "",
                   *PT.comparison_table(cmp_, args.study_comparison, None, {}, real=True), ""]
        s.links.append(Path(args.study_comparison))


def build(args, cfg) -> tuple[str, list[Path], dict]:
    """(page text, files the page links, seconds per figure)."""
    from pipeline.report import paper_tables as PT

    page = PG.Page(args.out)
    figdir = Path(args.figures)
    times: dict[str, float] = {}
    prm_raw = P.load_yaml(args.params)
    babbling, why_b = I.optional(args.babbling, I.metrics, "the babbling's twin statistics")

    # --- the real data first: the only like-for-like comparison with the paper
    s = page.section("The real iCub data (the paper's Tables 2 and 4, like for like)")
    study_section(page, s, args)

    # --- scale
    s = page.section("Simulated data: scale against the robot's")
    norm = None
    if Path(args.normalisation).exists():
        from pipeline.dataset.normalisation import Normalisation

        norm = Normalisation.load(args.normalisation)
        s.body += scale_lines(norm, babbling, args.babbling)
        s.links.append(Path(args.normalisation))
        if babbling is not None:
            s.links.append(Path(args.babbling))
    else:
        page.missing(s, "Ranges", f"`{args.normalisation}` does not exist")

    # --- the babbling data (the paper's figure of the self-exploration data)
    fr, why_f = I.optional(args.frames, SRC.babbling_frames, "the `track` stage writes it")
    if fr is None:
        page.missing(s, "Self-exploration figure", why_f)
    else:
        path = _timed(times, "babbling", FIG.babbling, figdir / "babbling.png", fr, cfg.figure_rows, cfg.dpi)
        page.figure(s, path, "self-exploration data", "The paper's figure of the self-exploration data from our babbling: "
                    f"joint positions q, the hand in the eyes v (tracked), the commands u, touch p (binary) and the "
                    f"sounding note s (MIDI), over babbling samples {cfg.figure_rows[0]}-{cfg.figure_rows[1] - 1} of "
                    f"{_from(page, args.frames)}; a gap where the hand is lost.")

    # --- tracking
    s = page.section("Hand tracking")
    tr, why = I.optional(args.tracking, I.metrics, "the `track` stage writes it")
    if tr is None:
        page.missing(s, "Tracking scores", why)
    else:
        ref = PG.headline_reference(tr, args.tracking)
        ov = I.get(tr, args.tracking, "overall")
        s.body += [f"The tracker finds the hand in each eye image (the paper's input v). Over {tr['frames']} "
                   f"stereo frames its median error is {PG.f2(ov[ref]['median_px'])} px (95th percentile "
                   f"{PG.f2(ov[ref]['p95_px'])} px) against the headline reference `{ref}`; the paper reports no "
                   f"tracking error. From {_from(page, args.tracking)}:", "", *PG.tracking_table(tr, args.tracking), ""]
        s.links.append(Path(args.tracking))
    for path in args.tracking_others or []:
        other, why = I.optional(path, I.metrics, "the `track` stage on an observed recording writes it")
        name = Path(path).stem.removeprefix("tracking_")
        if other is None:
            page.missing(s, f"Tracking of {name}", why)
            continue
        s.body += [f"Tracking the other agent `{other.get('agent', name)}` (its hand seen through the robot's eyes), from "
                   f"{_from(page, path)}:", "", *PG.tracking_table(other, path), ""]
        s.links.append(Path(path))

    # --- reconstruction
    s = page.section("Reconstruction (Table 2, simulated)")
    rec, why = I.optional(args.reconstruction, I.metrics, "the `evaluate` stage writes it")
    if rec is None:
        page.missing(s, "Reconstruction scores", why)
    else:
        block = I.get(rec, args.reconstruction, "scores/all")
        s.body += [f"The pipeline's model on the simulated test split ({block['rows']} rows), from "
                   f"{_from(page, args.reconstruction)}; Table 4's three cases below Table 2's ten:", "",
                   *PT.simulated_scores(rec, args.reconstruction, babbling), ""]
        s.links.append(Path(args.reconstruction))
    missing = [p for p in (args.test, args.model, args.normalisation) if not Path(p).exists()]
    if missing:
        page.missing(s, "Reconstruction figure", f"`{missing[0]}` does not exist")
    else:
        from pipeline.dataset import tables
        from pipeline.models import check_model_params, load_checkpoint
        from pipeline.report.series import reconstruct_cases
        from pipeline.report.sources import sound_scale

        prm = P.load(args.params, check_model_params)
        rows, samples, _ = tables.read_complete(args.test)
        model, _ = load_checkpoint(args.model)
        preds = reconstruct_cases(model, rows, {c: prm.case_masks[c] for c in cfg.reconstruction_cases}, norm)
        path = _timed(times, "reconstruction", FIG.reconstruction, figdir / "reconstruction.png", norm.denormalise(rows),
                      preds, samples, cfg.figure_rows, norm.units, cfg.dpi, sound_scale(args.normalisation))
        stop = min(cfg.figure_rows[1], len(rows))
        page.figure(s, path, "reconstruction", (
            f"Each panel is one channel at time t: the true signal (black) and the reconstruction "
            f"from {' and from '.join(f'`{c}`' for c in cfg.reconstruction_cases)} input (colours), the shaded band "
            f"+/- one predicted standard deviation; test rows {cfg.figure_rows[0]}-{stop - 1} (babbling samples "
            f"{int(samples[cfg.figure_rows[0]])}-{int(samples[stop - 1])}; a line breaks where the test split skips "
            "samples). Touch as 0 / 1, sound as the MIDI note (blank: silent)."))

    # --- prediction
    s = page.section("Prediction of own and others' motion")
    pm, why = I.optional(args.prediction, I.metrics, "the `predict` stage writes it")
    one, why_one = I.optional(args.one_step, I.prediction_one_step, "the `predict` stage writes it")
    multi, why_multi = I.optional(args.multi_step, I.prediction_multi_step, "the `predict` stage writes it")
    if pm is None:
        page.missing(s, "Prediction scores", why)
    else:
        s.body += ["Seeing only a hand's position in the eyes now and one step before, the model predicts the next "
                   "positions; fed its own prediction back, further steps (open loop). Every row beside the two "
                   f"predictions that use no model. From {_from(page, args.prediction)}:", "",
                   *PG.prediction_table(pm, args.prediction, babbling), ""]
        s.links.append(Path(args.prediction))
    if one is None:
        page.missing(s, "One-step figures", why_one)
    else:
        sources = list(dict.fromkeys(one["source"].astype(str)))
        if "self" in sources:
            path = _timed(times, "one_step", FIG.one_step, figdir / "prediction_one_step.png", one, "self", dpi=cfg.dpi)
            page.figure(s, path, "one-step prediction", "One step ahead, the robot's own hand (test split; the title "
                        "names the samples drawn, one contiguous run): the true position (black) and the predicted "
                        "mean with +/- one std (blue), per image coordinate.")
        others = [x for x in sources if x != "self"]
        if others:
            path = _timed(times, "others", FIG.others, figdir / "prediction_others.png", one, others, dpi=cfg.dpi)
            page.figure(s, path, "others' prediction", f"The same one-step prediction for the other agents "
                        f"({', '.join(others)}), seen only through the robot's eyes; a line breaks where the hand was "
                        "not tracked.")
        else:
            page.missing(s, "Others' prediction figure", f"`{args.one_step}` holds no source but self")
    if multi is None:
        page.missing(s, "Multi-step figure", why_multi)
    elif (multi["source"].astype(str) == "self").any():
        ms = pm.get("self", {}).get("multi_step") if pm else None
        frames_cycle = fr[["sample", "cycle"]] if fr is not None else None
        if frames_cycle is not None:
            swing = PG.swing_table(multi, frames_cycle)
            if swing:
                s.body += ["Within the swing in progress (rollouts whose predicted sample is still in the start's "
                           "babbling cycle, as the paper's Fig. 8 follows one swing), px per eye, from "
                           f"{_from(page, args.multi_step)} and the frames' cycles:", "", *swing, ""]
        path = _timed(times, "multi_step", FIG.multi_step, figdir / "prediction_multi_step.png", multi, ms, "self",
                      cfg.multi_step_start, cfg.dpi, frames_cycle)
        page.figure(s, path, "multi-step prediction", "One open-loop rollout (the prediction fed back as the next "
                    "input) against the truth, per coordinate, started two samples into a babbling swing as the "
                    "paper's figure (the dotted lines: the next swings' starts); the last panel: the error per eye "
                    "against the steps ahead over all rollouts, the model beside holding still and constant "
                    "velocity (dots: the horizons of prediction.json).")

    # --- imitation
    s = page.section("Imitation")
    im, why = I.optional(args.imitation, I.metrics, "the `imitate` stage writes it")
    traj, why_t = I.optional(args.trajectories, I.imitation, "the `imitate` stage writes it")
    if im is None:
        page.missing(s, "Imitation scores", why)
    else:
        s.body += ["The robot follows a target trajectory in its eyes, in closed loop with the tracker. Every "
                   "controller of the run, each scored against the tracked hand (what the robot sees) and against "
                   "ground truth (the hand mesh centre projected). `model (MVAE loop)` is the paper's method; the "
                   "Cartesian controllers are ours (the paper's baseline was the iCub's own Cartesian controller, "
                   "whose numbers sit in the paper column); the oracle places the tracked point itself, which the "
                   "robot cannot know: a reference, not a contender."
                   + (f" This run's `imitate` stage took {PG.f2(im.get('runtime_s'), 1)} s (`runtime_s`)."
                      if im.get("runtime_s") is not None else "")
                   + f" From {_from(page, args.imitation)}:", "", *PG.imitation_table(im, args.imitation, babbling), ""]
        s.links.append(Path(args.imitation))
    if traj is None:
        page.missing(s, "Imitation figures", why_t)
    else:
        keys = FIG_keys(args, traj)
        path = _timed(times, "imitation_image", FIG.imitation_image, figdir / "imitation_image.png", traj, cfg.dpi, keys)
        page.figure(s, path, "imitation, image plane", "The target (grey) and each controller (legend), in the left "
                    "and the right eye's image, a row per target; the oracle reference dashed. Key presses: where the "
                    "demonstration struck a key (grey stars, on the target) and where each controller did (its colour, "
                    "triangles).")
        path = _timed(times, "imitation_profiles", FIG.imitation_profiles, figdir / "imitation_profiles.png", traj,
                      cfg.dpi, keys)
        page.figure(s, path, "imitation, x / y profiles", "The same runs as x and y against time (the left eye as in "
                    "the paper's figure, the right eye beside it) and, for a target with notes, the keys: the notes "
                    "demonstrated (grey) and those each controller played (its colour), as MIDI notes against time.")

    # --- comparison
    s = page.section("Comparison with other models (Table 4, simulated)")
    cmp_, why = I.optional(args.comparison, I.metrics, "the `compare` stage writes it")
    if cmp_ is None:
        page.missing(s, "Comparison", why)
    else:
        n = sorted({len(m.get("seeds", [])) for m in cmp_.get("models", [])})
        cp = prm_raw.get("comparison", {})
        s.body += [f"**The main pipeline's quick comparison, not the paper's protocol**: {'/'.join(map(str, n))} "
                   f"seed(s) per model, the baselines at {cp.get('epochs_scale', '?')} x their recipes' epochs "
                   f"(`params.yaml: comparison`), on the simulated data; the paper's numbers are the real iCub's. "
                   f"The ten-seed comparison at full budget is the real-data one above. From "
                   f"{_from(page, args.comparison)}:", "",
                   *PT.comparison_table(cmp_, args.comparison, args.comparison_params, prm_raw), ""]
        s.links.append(Path(args.comparison))
        path = _timed(times, "comparison", FIG.comparison, figdir / "comparison.png", cmp_, cfg.dpi)
        page.figure(s, path, "comparison chart", "Per case, each model's median MSE% (point) with whiskers Q1-Q3 "
                    "where it has five seeds or more, the paper's median (red diamond) with its Q1-Q3; log axis, no bars: "
                    "the paper's Fig. 12.")

    # --- summary
    s = page.section("Summary (the paper's Table 3, simulated)")
    summ, why = I.optional(args.summary, I.metrics, "the `summarise` stage writes it")
    if summ is None:
        page.missing(s, "Summary table", why)
    else:
        s.body += [f"From {_from(page, args.summary)}:", "", *PT.summary_table(summ, args.summary, babbling), ""]
        s.links.append(Path(args.summary))

    # --- training
    s = page.section("Training curves")
    curves, why = I.optional(args.dvclive, I.dvclive_curves, "the `train` stage's dvclive folder")
    if curves is None:
        page.missing(s, "Training curves", why)
    else:
        path = _timed(times, "training", FIG.training, figdir / "training.png", curves, cfg.dpi)
        last = {k: float(v[k].iloc[-1]) for k, v in curves.items() if k in ("forward_model", "inverse_model", "imitation")}
        page.figure(s, path, "training curves", "Each training curve in its own panel (log scale) and the held-out "
                    "scores every few epochs" + (": at the last evaluation " + ", ".join(f"{k} {PG.f2(v)}" for k, v in
                                                                                          last.items()) if last else "")
                    + f" (MSE%). From `{args.dvclive}`; `dvc plots show` draws the same curves.")

    # --- recordings
    s = page.section("Recordings (rerun)")
    s.body += ["Open one with `rerun reports/recordings/<name>.rrd` (rerun-sdk 0.41.0): each opens on a default layout. "
               "Entity paths and timelines: `docs/inspection.md`.", "",
               *PG.recordings_table(page, {k: (Path(args.recordings) / f"{k}.rrd", v) for k, v in RECORDINGS.items()}), ""]

    intro = ["# Results: Zambelli, Cully, Demiris 2019 reproduced", "",
             "Written by `python -m pipeline report` (the `report` stage; `dvc repro` rebuilds it). Every number of ours "
             "below is read from the metrics files named beside it; the paper's numbers sit beside ours. MSE% is the "
             "paper's error unit: the mean squared error on the [-1, 1] scale divided by 4, times 100. A verdict "
             "against the paper (at or below / above) names its reference and is given only like for like: on the "
             "real-data study, or on a simulated statistic whose scale is checked against the robot's; elsewhere "
             "ours and the paper's stand side by side (\"different scale\")."]
    return page.render(intro), page.links, times


def FIG_keys(args, traj):
    """Key presses for the imitation figures: per target, the demonstrated note-ons (time from
    the target's start, note) and per controller the played ones."""
    from pipeline.report.sources import key_presses

    return key_presses(args.notes, args.observed, traj)


def run(args) -> int:
    cfg = from_params(P.load_yaml(args.params), args.params)
    log.info("report params: %s", cfg)
    np.random.seed(0)
    text, links, times = build(args, cfg)
    gone = [p for p in links if not p.exists()]
    if gone:
        raise DataError(gone[0], "the page links this file but it was not written")
    write_text(args.out, text)
    log.info("wrote %s (%d linked files); figure seconds: %s", args.out, len(links), times)
    print(f"wrote {args.out}: {len(links)} linked files; figures {times}")
    return 0
