"""`report`: the paper's figures (PNG) and the one-page report (reports/README.md).

    python -m pipeline report --params params.yaml --out reports/README.md --figures reports/figures

Reads every stage's metrics and tables (pipeline/report/inputs.py); a missing input leaves its
section "not available" with the reason. Numbers on the page are read from the files.
"""

from __future__ import annotations

import logging
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline import params as P
from pipeline.errors import DataError
from pipeline.evaluation.compare import chart
from pipeline.io import write_text
from pipeline.evaluation.scored import scored_rows
from pipeline.paper import TABLE3 as T3, TABLE3_UNITS as U
from pipeline.report import figures as FIG, inputs as I, page as PG, sources as SRC
from pipeline.report.config import ReportConfig, from_params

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
    a("--model", default="models/mvae/seed_0.pt", help="checkpoint (the reconstruction figure)")
    a("--normalisation", default="data/processed/normalisation.json", help="normalisation.json of the dataset")
    a("--frames", default="data/processed/frames.parquet", help="the babbling's frames (the self-exploration figure)")
    a("--babbling", default="reports/metrics/babbling.json",
      help="the babbling's statistics beside the real robot's, with tolerance verdicts (the scale checks)")
    a("--reconstruction", default="reports/metrics/reconstruction.json", help="metrics of `evaluate`")
    a("--summary", default="reports/metrics/summary.json", help="the Table 3 cells (`summarise`)")
    a("--comparison", default="studies/sim_comparison/reports/comparison.json", help="JSON of `compare` (the simulated comparison, optional)")
    a("--comparison-params", default="studies/sim_comparison/runs/params", help="the compared models' params (their epochs)")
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
    from pipeline.capture.statistics import held_out_markdown, markdown

    try:
        table = markdown(babbling)
        held_out = held_out_markdown(babbling)  # the checks no simulator parameter was fitted to
    except (KeyError, TypeError) as exc:  # verdicts without their values: the scale checks above still hold
        return f"`{path}` holds the verdicts but not the statistics' values (no {exc}): no table of the twin."
    out = babbling.get("out_of_tolerance") or []
    exact = {k: v for k, v in (babbling.get("exact_projection") or {}).items()
             if isinstance(v, dict) and v.get("in_tolerance") is False}
    verdict = (f"Out of tolerance: {', '.join(out)} (docs/simulation.md says why)." if out
               else "Every statistic of the tracked v above is within tolerance.")
    if exact:
        # the same statistics on the hand's exact projection: what the injected tracker noise does
        verdict += (" On the exact projection of the hand (`exact_projection`: no tracker, no noise) "
                    + ", ".join(f"`{k}` is {PG.f2(v.get('value'), 3)} (accepted {PG.f2((v.get('accepted') or [None])[0], 3)}"
                                f"-{PG.f2((v.get('accepted') or [None, None])[-1], 3)})" for k, v in exact.items())
                    + ": out of tolerance. White noise is injected into the tracked positions (`track.noise_px`, "
                      "tuned on these two errors), and it is what brings them in.")
    return (f"The babbling against the real robot's (`{path}`: v {babbling.get('v', 'see the file')}):\n\n"
            + table + "\n\n" + verdict + (f"\n\n{held_out}" if held_out else ""))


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


INTRO = ["# Results: Zambelli, Cully, Demiris 2019 reproduced", "",
         "Written by `python -m pipeline report` (the `report` stage; `dvc repro` rebuilds it). Every number of ours "
         "below is read from the metrics files named beside it; the paper's numbers sit beside ours. MSE% is the "
         "paper's error unit: the mean squared error on the [-1, 1] scale divided by 4, times 100. A verdict "
         "against the paper (at or below / above) names its reference and is given only like for like: on the "
         "real-data study first below, the same code on the authors' own recordings. The rest of the page is a "
         "simulated iCub, easier than the real one (the summary's last column: the same code's error on the twin "
         "against on the robot's data, under 1 in most cells): its cells stand beside the paper's, not judged "
         "against them, because every statistic that sets their scale was a target of the simulator's tuning "
         "(`reports/metrics/babbling.json`, `tuned_by`). Every simulated figure is the median over three seeds "
         "with its range [min-max]; a verdict against a baseline holds in every seed, else \"inside the spread\"."]


@dataclass
class Build:
    """What every section of the page reads: the page being built, the stage's arguments and
    config, and the inputs more than one section uses (read once, by ``load``)."""

    page: PG.Page
    args: object
    cfg: ReportConfig
    prm_raw: dict  # params.yaml as read (the comparison's epochs)
    babbling: dict | None  # babbling.json: the scale checks behind every verdict
    norm: object | None  # normalisation.json (None: it does not exist)
    frames: pd.DataFrame | None  # the babbling's frames (the self-exploration and multi-step figures)
    why_frames: str | None
    times: dict[str, float] = field(default_factory=dict)  # seconds per figure

    def timed(self, name: str, fn, *args, **kw) -> Path:
        return _timed(self.times, name, fn, *args, **kw)

    def source(self, path) -> str:
        return _from(self.page, path)

    def figure_path(self, name: str) -> Path:
        return Path(self.args.figures) / f"{name}.png"


def load(args, cfg) -> Build:
    """The inputs several sections share; each section reads its own metrics itself."""
    prm_raw = P.load_yaml(args.params)
    babbling, _ = I.optional(args.babbling, I.metrics, "the babbling's twin statistics")
    norm = None
    if Path(args.normalisation).exists():
        from pipeline.dataset.normalisation import Normalisation

        norm = Normalisation.load(args.normalisation)
    frames, why_frames = I.optional(args.frames, SRC.babbling_frames, "the `track` stage writes it")
    return Build(PG.Page(args.out), args, cfg, prm_raw, babbling, norm, frames, why_frames)


def build(args, cfg) -> tuple[str, list[Path], dict]:
    """(page text, files the page links, seconds per figure)."""
    b = load(args, cfg)
    for section in SECTIONS:
        section(b)
    return b.page.render(INTRO), b.page.links, b.times


# The paper's training and data settings that this project departs from (docs/departures.md):
# its Section 3 ("The ReLU activation function is used throughout the network") and Appendix B
# (80000 epochs, learning rate 0.00005, batch 1000), and the authors' data (sound: the MIDI note
# over their highest note, 72; the babbling: u_j = a_j sin(w t), a_j random per cycle)
PAPER = {"activation": "relu", "nll": "the plain Gaussian NLL", "latent": "a sample", "input_noise": "none",
         "epochs": 80000, "lr": 5e-5, "batch_size": 1000, "babbling": "random amplitudes per cycle",
         "highest_note": 72, "std": "the model's own"}


def departures_lines(page, prm: dict) -> list[str]:
    """The model and data as this run sets them against the paper's, each with its link to
    docs/departures.md: read from params.yaml, so an ablation's page says what it ran."""
    g = lambda section, key, default="?": (prm.get(section) or {}).get(key, default)  # noqa: E731
    link = page.departures()
    beta = g("train", "nll_beta")
    rows = [
        ("activation", PAPER["activation"], g("model", "activation")),
        ("likelihood", PAPER["nll"], f"beta-NLL, beta = {beta}" if beta not in (0, 0.0, "?") else "the plain Gaussian NLL"),
        ("the latent while training", PAPER["latent"], "a sample" if g("model", "sample_latent", False) else "its mean"),
        ("input jitter", PAPER["input_noise"], f"Gaussian, std {g('train', 'input_noise')}, decaying with the learning rate"
         if g("train", "input_noise", 0) else "none"),
        ("schedule", f"{PAPER['epochs']:,} epochs at lr {PAPER['lr']:g}, batch {PAPER['batch_size']}",
         f"{g('train', 'epochs')} epochs at lr {g('train', 'lr')} (cosine decay), batch {g('train', 'batch_size')}"),
        ("the babbling (simulated)", PAPER["babbling"], "out and back: each cycle home and out in turn, as the real "
         "robot's recording shows" if g("babble", "pattern") == "out_and_back" else str(g("babble", "pattern"))),
        ("the sound scale", f"note / {PAPER['highest_note']} (the authors' highest note)",
         f"note / {g('dataset', 'highest_note')} (our keyboard's highest note)"),
        ("the predicted std", PAPER["std"], "rescaled per v channel after training (`predict.calibrate`)"
         if g("predict", "calibrate", False) else PAPER["std"]),
    ]
    return ["The model on this page is the paper's architecture (the multimodal VAE of its Appendix B) trained with "
            "its four-case augmentation, but not the paper's method as published: it departs from it where the "
            f"table below says, each one a parameter of `params.yaml`, every row explained in {link}. So \"the "
            "model\" below is this project's MVAE, not the paper's trained network. The real-data study above "
            "departs in the same places with its own values, chosen on its folds (`studies/icub2019/params.yaml`).", "",
            "| what | the paper | this run (`params.yaml`) |", "|---|---|---|",
            *[f"| {what} | {paper} | {ours} |" for what, paper, ours in rows], ""]


def departures_section(b: Build) -> None:
    s = b.page.section("The model, and where it departs from the paper")
    s.body += departures_lines(b.page, b.prm_raw)
    s.links.append(PG.DEPARTURES)


def real_data_section(b: Build) -> None:
    """The real data first: the only like-for-like comparison with the paper."""
    s = b.page.section("The real iCub data (the paper's Tables 2 and 4, like for like)")
    study_section(b.page, s, b.args)


def scale_section(b: Build) -> None:
    s = b.page.section("Simulated data: scale against the robot's")
    if b.norm is None:
        b.page.missing(s, "Ranges", f"`{b.args.normalisation}` does not exist")
    else:
        s.body += scale_lines(b.norm, b.babbling, b.args.babbling)
        s.links.append(Path(b.args.normalisation))
        if b.babbling is not None:
            s.links.append(Path(b.args.babbling))
    babbling_figure(b, s)


def babbling_figure(b: Build, s) -> None:
    """The paper's figure of the self-exploration data, from our babbling."""
    if b.frames is None:
        b.page.missing(s, "Self-exploration figure", b.why_frames)
        return
    rows = b.cfg.figure_rows
    path = b.timed("babbling", FIG.babbling, b.figure_path("babbling"), b.frames, rows, b.cfg.dpi)
    b.page.figure(s, path, "self-exploration data", "The paper's figure of the self-exploration data from our babbling: "
                  f"joint positions q, the hand in the eyes v (tracked), the commands u, touch p (binary) and the "
                  f"sounding note s (MIDI), over babbling samples {rows[0]}-{rows[1] - 1} of "
                  f"{b.source(b.args.frames)}; a gap where the hand is lost.")


def tracking_section(b: Build) -> None:
    s = b.page.section("Hand tracking")
    tr, why = I.optional(b.args.tracking, I.metrics, "the `track` stage writes it")
    if tr is None:
        b.page.missing(s, "Tracking scores", why)
    else:
        ref = PG.headline_reference(tr, b.args.tracking)
        ov = I.get(tr, b.args.tracking, "overall")
        s.body += [f"The tracker finds the hand in each eye image (the paper's input v). Over {tr['frames']} "
                   f"stereo frames its median error is {PG.f2(ov[ref]['median_px'])} px (95th percentile "
                   f"{PG.f2(ov[ref]['p95_px'])} px) against the headline reference `{ref}`; the paper reports no "
                   f"tracking error. From {b.source(b.args.tracking)}:", "",
                   *PG.tracking_table(tr, b.args.tracking), "",
                   *PG.tracking_caveats(tr, b.args.tracking, I.frames_info(b.args.frames)), ""]
        s.links.append(Path(b.args.tracking))
    for path in b.args.tracking_others or []:
        tracking_other(b, s, path)


def tracking_other(b: Build, s, path) -> None:
    """The tracker's scores on another agent's recording (its hand seen through the robot's eyes)."""
    other, why = I.optional(path, I.metrics, "the `track` stage on an observed recording writes it")
    name = Path(path).stem.removeprefix("tracking_")
    if other is None:
        b.page.missing(s, f"Tracking of {name}", why)
        return
    s.body += [f"Tracking the other agent `{other.get('agent', name)}` (its hand seen through the robot's eyes), from "
               f"{b.source(path)}:", "", *PG.tracking_table(other, path), ""]
    s.links.append(Path(path))


def reconstruction_section(b: Build) -> None:
    from pipeline.report import paper_tables as PT

    s = b.page.section("Reconstruction (Table 2, simulated)")
    rec, why = I.optional(b.args.reconstruction, I.metrics, "the `evaluate` stage writes it")
    if rec is None:
        b.page.missing(s, "Reconstruction scores", why)
    else:
        scored = scored_rows(rec, b.args.reconstruction)
        block = I.get(rec, b.args.reconstruction, f"scores/{scored}")
        s.body += [f"**Rows scored:** `{scored}`, {block['rows']} rows of the simulated test split (`evaluate --rows`, "
                   "written as `scored` in reconstruction.json): every simulated reconstruction cell on this page (Tables 2 and 4 here, the summary, the comparison) and `metrics/headline.json` "
                   "score this one row set.", "",
                   f"The pipeline's model on it, from {b.source(b.args.reconstruction)}; Table 4's three cases below "
                   "Table 2's ten:", "",
                   *PT.simulated_scores(rec, b.args.reconstruction, b.babbling), ""]
        s.links.append(Path(b.args.reconstruction))
    missing = [p for p in (b.args.test, b.args.model, b.args.normalisation) if not Path(p).exists()]
    if missing:
        b.page.missing(s, "Reconstruction figure", f"`{missing[0]}` does not exist")
    else:
        reconstruction_figure(b, s)


def reconstructed(b: Build):
    """(test rows, their samples, case -> (mean, std) in physical units) for the figure."""
    from pipeline.dataset import tables
    from pipeline.models import check_model_params, load_checkpoint
    from pipeline.report.series import reconstruct_cases

    prm = P.load(b.args.params, check_model_params)
    rows, samples, _ = tables.read_complete(b.args.test)
    model, _ = load_checkpoint(b.args.model)
    masks = {c: prm.case_masks[c] for c in b.cfg.reconstruction_cases}
    return rows, samples, reconstruct_cases(model, rows, masks, b.norm)


def reconstruction_figure(b: Build, s) -> None:
    from pipeline.report.sources import sound_scale

    cfg = b.cfg
    rows, samples, preds = reconstructed(b)
    path = b.timed("reconstruction", FIG.reconstruction, b.figure_path("reconstruction"), b.norm.denormalise(rows),
                   preds, samples, cfg.figure_rows, b.norm.units, cfg.dpi, sound_scale(b.args.normalisation))
    start, stop = cfg.figure_rows[0], min(cfg.figure_rows[1], len(rows))
    b.page.figure(s, path, "reconstruction", (
        f"Each panel is one channel at time t: the true signal (black) and the reconstruction "
        f"from {' and from '.join(f'`{c}`' for c in cfg.reconstruction_cases)} input (colours), the shaded band "
        f"+/- one predicted standard deviation; test rows {start}-{stop - 1} (babbling samples "
        f"{int(samples[start])}-{int(samples[stop - 1])}; a line breaks where the test split skips "
        "samples). Touch as 0 / 1, sound as the MIDI note (blank: silent)."))


def prediction_section(b: Build) -> None:
    s = b.page.section("Prediction of own and others' motion")
    a = b.args
    pm, why = I.optional(a.prediction, I.metrics, "the `predict` stage writes it")
    one, why_one = I.optional(a.one_step, I.prediction_one_step, "the `predict` stage writes it")
    multi, why_multi = I.optional(a.multi_step, I.prediction_multi_step, "the `predict` stage writes it")
    if pm is None:
        b.page.missing(s, "Prediction scores", why)
    else:
        s.body += ["Seeing only a hand's position in the eyes now and one step before, the model predicts the next "
                   "positions; fed its own prediction back, further steps (open loop). Every row beside the two "
                   f"predictions that use no model. From {b.source(a.prediction)}:", "",
                   *PG.prediction_table(pm, a.prediction, b.babbling, departures=b.page.departures()), ""]
        s.links.append(Path(a.prediction))
    if one is None:
        b.page.missing(s, "One-step figures", why_one)
    else:
        one_step_figures(b, s, one)
    if multi is None:
        b.page.missing(s, "Multi-step figure", why_multi)
    elif (multi["source"].astype(str) == "self").any():
        multi_step_figure(b, s, multi, pm)


def one_step_figures(b: Build, s, one: pd.DataFrame) -> None:
    """The robot's own hand one step ahead, and the other agents' beside."""
    dpi = b.cfg.dpi
    sources = list(dict.fromkeys(one["source"].astype(str)))
    if "self" in sources:
        path = b.timed("one_step", FIG.one_step, b.figure_path("prediction_one_step"), one, "self", dpi=dpi)
        b.page.figure(s, path, "one-step prediction", "One step ahead, the robot's own hand (test split; the title "
                      "names the samples drawn, one contiguous run): the true position (black) and the predicted "
                      "mean with +/- one std (blue), per image coordinate; the std is the model's rescaled after "
                      f"training by `predict.calibrate` ({b.page.departures()}).")
    others = [x for x in sources if x != "self"]
    if not others:
        b.page.missing(s, "Others' prediction figure", f"`{b.args.one_step}` holds no source but self")
        return
    path = b.timed("others", FIG.others, b.figure_path("prediction_others"), one, others, dpi=dpi)
    b.page.figure(s, path, "others' prediction", f"The same one-step prediction for the other agents "
                  f"({', '.join(others)}), seen only through the robot's eyes; a line breaks where the hand was "
                  "not tracked.")


def multi_step_figure(b: Build, s, multi: pd.DataFrame, pm: dict | None) -> None:
    """One open-loop rollout against the truth, and the error within the swing in progress."""
    ms = pm.get("self", {}).get("multi_step") if pm else None
    frames_cycle = b.frames[["sample", "cycle"]] if b.frames is not None else None
    swing = PG.swing_table(pm, b.args.prediction) if pm else []
    if swing:
        s.body += ["Within the swing in progress (rollouts whose predicted sample is still in the start's "
                   "babbling cycle, as the paper's Fig. 6 follows one swing; the median over seeds), from "
                   f"{b.source(b.args.prediction)} (`self.within_swing`):", "", *swing, ""]
    path = b.timed("multi_step", FIG.multi_step, b.figure_path("prediction_multi_step"), multi, ms, "self",
                   b.cfg.multi_step_start, b.cfg.dpi, frames_cycle)
    b.page.figure(s, path, "multi-step prediction", "One open-loop rollout (the prediction fed back as the next "
                  "input) against the truth, per coordinate, started two samples into a babbling swing as the "
                  "paper's Fig. 6 (the dotted lines: the next swings' starts); the band is +/- one predicted std as "
                  "the model outputs it at each step (px, rescaled by the one-step calibration, `predict.calibrate`, "
                  f"{b.page.departures()}), not propagated along "
                  "the rollout, which is why it stays narrow while the error grows. The last panel: the error per "
                  "eye against the steps ahead over all rollouts (their number falls at long horizons where the "
                  "test run ends; the title gives it), the model beside holding still and constant velocity "
                  "(dots: the horizons of prediction.json; a baseline beyond the axis is marked off scale).")


def imitation_section(b: Build) -> None:
    s = b.page.section("Imitation")
    im, why = I.optional(b.args.imitation, I.metrics, "the `imitate` stage writes it")
    traj, why_t = I.optional(b.args.trajectories, I.imitation, "the `imitate` stage writes it")
    if im is None:
        b.page.missing(s, "Imitation scores", why)
    else:
        imitation_scores(b, s, im)
    if traj is None:
        b.page.missing(s, "Imitation figures", why_t)
    else:
        imitation_figures(b, s, traj)


def imitation_scores(b: Build, s, im: dict) -> None:
    runtime = (f" This run's `imitate` stage took {PG.f2(im.get('runtime_s'), 1)} s (`runtime_s`)."
               if im.get("runtime_s") is not None else "")
    s.body += ["The robot follows a target trajectory in its eyes, in closed loop with the tracker. Every "
               "controller of the run, each scored against the tracked hand (what the robot sees) and against "
               "ground truth (the hand mesh centre projected). `model (MVAE loop)` is the paper's control loop (the "
               "target fed in place of v_t, the robot's own v and q fed back as t-1) run with this project's MVAE "
               f"and its departures ({b.page.departures()}); the Cartesian controllers are ours (the paper's "
               "baseline was the iCub's own Cartesian controller, whose number sits in the paper column); the "
               "oracle places the tracked point itself, which the robot cannot know: a reference, not a contender."
               + runtime + f" From {b.source(b.args.imitation)}:", "",
               *PG.imitation_table(im, b.args.imitation, b.babbling), ""]
    s.links.append(Path(b.args.imitation))


def imitation_figures(b: Build, s, traj: pd.DataFrame) -> None:
    keys = FIG_keys(b.args, traj)
    path = b.timed("imitation_image", FIG.imitation_image, b.figure_path("imitation_image"), traj, b.cfg.dpi, keys)
    b.page.figure(s, path, "imitation, image plane", "The target (grey) and each controller (legend), in the left "
                  "and the right eye's image, a row per target; the oracle reference dashed. Key presses: where the "
                  "demonstration struck a key (grey stars, on the target) and where each controller did (its colour, "
                  "triangles).")
    path = b.timed("imitation_profiles", FIG.imitation_profiles, b.figure_path("imitation_profiles"), traj,
                   b.cfg.dpi, keys)
    b.page.figure(s, path, "imitation, x / y profiles", "The same runs as x and y against time (the left eye as in "
                  "the paper's figure, the right eye beside it) and, for a target with notes, the keys: the notes "
                  "demonstrated (grey) and those each controller played (its colour), as MIDI notes against time.")


def page_scored(b: Build) -> str | None:
    """The page's one row set (reconstruction.json's ``scored``), None without the file."""
    rec, _ = I.optional(b.args.reconstruction, I.metrics, "")
    return None if rec is None else scored_rows(rec, b.args.reconstruction)


def comparison_section(b: Build) -> None:
    from pipeline.report import paper_tables as PT

    s = b.page.section("Comparison with other models (Table 4, simulated)")
    a = b.args
    cmp_, why = I.optional(a.comparison, I.metrics, "the simulated comparison writes it, "
                           "`bash studies/sim_comparison/run.sh` (not part of the default run)")
    if cmp_ is None:
        b.page.missing(s, "Comparison", why)
        return
    n = sorted({len(m.get("seeds", [])) for m in cmp_.get("models", [])})
    s.body += [f"The comparison's models on the simulated data (`studies/sim_comparison`): {'/'.join(map(str, n))} "
               f"seed{'s' if n != [1] else ''} per model, each at its recipe's epochs (the table's column); the "
               f"paper's numbers are the real iCub's, so no cell here is judged against them. A model is not marked "
               f"best: the rows differ in their training budgets. From {b.source(a.comparison)}:", "",
               *PT.comparison_table(cmp_, a.comparison, a.comparison_params, b.prm_raw, scored=page_scored(b)), ""]
    s.links.append(Path(a.comparison))
    path = b.timed("comparison", chart, b.figure_path("comparison"), cmp_, b.cfg.dpi)
    b.page.figure(s, path, "comparison chart", "Per case, each model's median MSE% (point) with whiskers Q1-Q3 "
                  "where it has five seeds or more, the paper's median (red diamond) with its Q1-Q3; log axis, no bars: "
                  "the paper's Fig. 11.")


def summary_section(b: Build) -> None:
    from pipeline.report import paper_tables as PT

    s = b.page.section("Summary (the paper's Table 3, simulated)")
    summ, why = I.optional(b.args.summary, I.metrics, "the `summarise` stage writes it")
    if summ is None:
        b.page.missing(s, "Summary table", why)
        return
    s.body += [f"From {b.source(b.args.summary)}:", "", *PT.summary_table(summ, b.args.summary, b.babbling), ""]
    s.links.append(Path(b.args.summary))


def training_section(b: Build) -> None:
    s = b.page.section("Training curves")
    curves, why = I.optional(b.args.dvclive, I.dvclive_curves, "the `train` stage's dvclive folder")
    if curves is None:
        b.page.missing(s, "Training curves", why)
        return
    path = b.timed("training", FIG.training, b.figure_path("training"), curves, b.cfg.dpi)
    last = {k: float(v[k].iloc[-1]) for k, v in curves.items() if k in ("forward_model", "inverse_model", "imitation")}
    at_last = (": at the last evaluation " + ", ".join(f"{k} {PG.f2(v)}" for k, v in last.items())) if last else ""
    b.page.figure(s, path, "training curves", "Each training curve of one training (this folder's seed) in its own "
                  "panel (log scale), and its scores on every row of the test split every few epochs" + at_last
                  + f" (MSE%; one seed on all rows: not the tables' medians over seeds on the scored rows). From "
                  f"`{b.args.dvclive}`; `dvc plots show` draws the same curves.")


def recordings_section(b: Build) -> None:
    s = b.page.section("Recordings (rerun)")
    files = {k: (Path(b.args.recordings) / f"{k}.rrd", v) for k, v in RECORDINGS.items()}
    s.body += ["Open one with `rerun reports/recordings/<name>.rrd` (rerun-sdk 0.41.0): each opens on a default layout. "
               "Entity paths and timelines: `docs/inspection.md`.", "", *PG.recordings_table(b.page, files), ""]


# the page's sections, top to bottom
SECTIONS = (real_data_section, departures_section, scale_section, tracking_section, reconstruction_section, prediction_section,
            imitation_section, comparison_section, summary_section, training_section, recordings_section)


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
