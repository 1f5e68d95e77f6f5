"""rerun recordings (`.rrd`) of the evaluations, each saved with a default blueprint.

Entity paths (every name derived from ``pipeline.layout`` or the input tables; docs/inspection.md):

Every time series breaks (a Clear, which rerun's time series view draws as a hole) where its
values are missing and, on ``sample``, where the test split skips samples; the time series
views hide their legends (the view's name gives the colours; hovering a line names it).

- reconstruction.rrd: ``reconstruction/<case>/<block>/<channel>/{true,mean,upper,lower}``,
  e.g. ``reconstruction/complete/q_t/shoulder_pitch/mean``; <block> is a layout block (q_t,
  q_prev, ...), values in physical units (normalisation.json), upper/lower = mean +/- one std;
  timelines ``step`` (row of the test table) and ``sample`` (the sample number).
- prediction.rrd: ``prediction/one_step/<source>/<v>/{true,mean,upper,lower}`` on ``sample``;
  ``prediction/multi_step/<source>/<eye>/{true,mean}`` (line strips of the rollout in the image
  plane, eye L or R) and ``.../std`` (points at the predicted means, radius = the predicted std)
  on ``start`` (the sample a rollout starts from) and on ``sample`` at that sample.
- imitation.rrd: ``imitation/<target>/<eye>/{target,model,cartesian}`` (image plane) over
  ``imitation/<target>/<eye>/background`` (the babbling's eye image nearest in joint angles to
  each step of the model's run, on ``step`` and ``time``; absent without a capture),
  ``imitation/<target>/<controller>/v/<v>/{target,executed,true}`` (px),
  ``imitation/<target>/<controller>/arm/<link>`` (a transform per step, its mesh below it) and
  ``imitation/<target>/<controller>/keys`` (notes played); timelines ``step`` and ``time``.
- tracking.rrd: ``tracking/<eye>/image``, ``tracking/<eye>/{tracked,true}`` (points),
  ``tracking/<eye>/error_px``; timelines ``sample`` and ``time``.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb
from tqdm import tqdm

from pipeline import layout
from pipeline.dataset.normalisation import Normalisation
from pipeline.errors import DataError
from pipeline.io import atomic_path, sha256
from pipeline.report import inputs as I
from pipeline.report.series import reconstruct_cases

log = logging.getLogger(__name__)

APP = "icub_mvae"  # application id: f"{APP}_{kind}", one per kind of recording
WIDTH, HEIGHT = 320, 240  # the eye cameras' image size (pipeline/simulation/cameras.py; checked in tests)
SERIES = ("true", "mean", "upper", "lower")
STYLE = {  # series -> (colour, width)
    "true": ([0, 0, 0], 1.5), "mean": ([31, 119, 180], 1.5),
    "upper": ([158, 202, 225], 0.8), "lower": ([158, 202, 225], 0.8),
    "target": ([128, 128, 128], 1.5), "executed": ([44, 160, 44], 1.5),
}
TARGET_COLOUR = [110, 110, 110]
EYE_COLOUR = {"L": [31, 119, 180], "R": [255, 127, 14]}  # tracking error per eye


def application_id(kind: str) -> str:
    """One per kind of recording: the viewer keeps a blueprint per application id, so that
    recordings of one kind share a layout and recordings of different kinds do not."""
    return f"{APP}_{kind}"


def recording_id(kind: str, inputs: dict, params) -> str:
    """``<kind>-<hash>`` of the input files' sha256 and the params that shape the recording:
    the same inputs give the same id, other inputs another (the viewer merges recordings that
    share an id). ``inputs``: name -> path (None for an input left out)."""
    digests = {name: (None if path is None else sha256(path)) for name, path in sorted(inputs.items())}
    blob = json.dumps({"kind": kind, "inputs": digests, "params": params}, sort_keys=True, default=str)
    return f"{kind}-{hashlib.sha256(blob.encode()).hexdigest()[:24]}"


def save(path, blueprint, fill, kind: str, recording_id: str) -> dict:
    """Write a recording: ``fill(rec)`` logs into it; saved atomically with ``blueprint``.
    Returns {path, bytes, recording_id}. The recording is built in memory and its bytes are
    written by this process, not by rerun's file sink, whose writer thread waits forever on a
    write that fails (a full disk): here a failed write is an OSError the atomic writer names."""
    path = Path(path)
    rec = rr.RecordingStream(application_id(kind), recording_id=recording_id)
    rec.set_log_time_enabled(False)  # content depends on the inputs only, not the clock
    memory = rec.memory_recording()
    try:
        rec.send_blueprint(blueprint, make_active=False, make_default=True)
        fill(rec)
        rec.flush()
        data = memory.drain_as_bytes()
    finally:
        rec.disconnect()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return {"path": str(path), "bytes": path.stat().st_size, "recording_id": recording_id}


def _style(rec, entity: str, series: str, name: str | None = None) -> None:
    colour, width = STYLE[series]
    rec.log(entity, rr.SeriesLines(colors=[colour], widths=[width], names=[name or series]), static=True)


def _time_columns(indexes: dict[str, np.ndarray], rows) -> list:
    return [rr.TimeColumn(k, sequence=np.asarray(v, dtype=np.int64)[rows]) if k != "time"
            else rr.TimeColumn(k, duration=np.asarray(v, dtype=np.float64)[rows]) for k, v in indexes.items()]


def breaks(indexes: dict[str, np.ndarray], values: np.ndarray, gaps: str | None = None) -> list[dict[str, np.ndarray]]:
    """Where a series' line must break, as the times of a Clear (rerun's time series view
    draws a Clear as a hole in the line; a NaN is not drawn but joined across): at the first
    row of every run of non-finite values (on every timeline), and, on the ``gaps`` timeline,
    one tick after the last row before a jump of more than one (a gap in the samples)."""
    values = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(values)
    out = []
    first_bad = np.nonzero(~ok & np.concatenate([[True], ok[:-1]]))[0]
    first_bad = first_bad[first_bad > 0] if ok.any() else first_bad[:0]
    if len(first_bad):
        out.append({k: np.asarray(v)[first_bad] for k, v in indexes.items()})
    if gaps is not None:
        t = np.asarray(indexes[gaps], dtype=np.int64)
        jump = np.nonzero(np.diff(t) > 1)[0]
        if len(jump):
            out.append({gaps: t[jump] + 1})
    return out


def _scalars(rec, entity: str, indexes: dict[str, np.ndarray], values: np.ndarray, gaps: str | None = None) -> None:
    """The finite values as Scalars on every timeline of ``indexes``, the line broken (a
    Clear) where values are missing and, on the ``gaps`` timeline, where the samples jump."""
    values = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(values)
    if not ok.any():
        return
    rec.send_columns(entity, indexes=_time_columns(indexes, ok), columns=rr.Scalars.columns(scalars=values[ok]))
    for at in breaks(indexes, values, gaps):
        n = len(next(iter(at.values())))
        rec.send_columns(entity, indexes=_time_columns(at, slice(None)),
                         columns=rr.Clear.columns(is_recursive=np.zeros(n, dtype=bool)))


def _band(rec, base: str, indexes, true, mean, std, label: str | None = None, gaps: str | None = None) -> None:
    """true / mean / upper / lower series under ``base``, named "<label> <series>", each
    broken where it is missing or where the ``gaps`` timeline jumps."""
    for series, values in (("true", true), ("mean", mean), ("upper", mean + std), ("lower", mean - std)):
        if values is None:
            continue
        _style(rec, f"{base}/{series}", series, f"{label} {series}" if label else None)
        _scalars(rec, f"{base}/{series}", indexes, values, gaps)


BAND_KEY = "black: true, blue: mean, light blue: mean +/- one std"
NO_LEGEND = rrb.PlotLegend(visible=False)  # a legend of four or more series covers half a panel: names on hover


def series_view(origin: str, name: str, legend=NO_LEGEND, **kw) -> rrb.TimeSeriesView:
    """A time series view whose legend hides no data: hidden (the view's name says the
    colours; hovering a line names it) unless ``legend`` places it."""
    return rrb.TimeSeriesView(origin=origin, name=name, plot_legend=legend, **kw)


def _image_bounds() -> rrb.VisualBounds2D:
    return rrb.VisualBounds2D(x_range=[0, WIDTH], y_range=[0, HEIGHT])


def _image_border(rec, entity: str) -> None:
    rec.log(entity, rr.Boxes2D(mins=[[0, 0]], sizes=[[WIDTH, HEIGHT]], colors=[[200, 200, 200]]), static=True)


# --- reconstruction ---------------------------------------------------------------------

def reconstruction_entity(case: str, column: int, series: str) -> str:
    channel = layout.CHANNELS[column]
    block, name = channel.split(".", 1)
    return f"reconstruction/{case}/{block}/{name}/{series}"


def reconstruction_blueprint(cases, norm: Normalisation) -> rrb.Blueprint:
    """A tab per case, a panel per channel at t (its own axis and legend: true, mean and the
    +/- one std band of that channel only); the t-1 channels are in the entity tree."""
    tabs = []
    for case in cases:
        views = [series_view(reconstruction_entity(case, c, "x").rsplit("/", 1)[0],
                             f"{case}: {layout.CHANNELS[c]} ({norm.units[c]}; {BAND_KEY})")
                 for b in layout.BLOCKS.values() if b.time == "t" for c in range(b.start, b.stop)]
        tabs.append(rrb.Grid(*views, name=case, grid_columns=4))
    return rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=False)


def write_reconstruction(path, model, rows, samples, masks: dict[str, np.ndarray], norm: Normalisation,
                         recording_id: str) -> dict:
    truth = norm.denormalise(rows)
    preds = reconstruct_cases(model, rows, masks, norm)
    idx = {"step": np.arange(len(rows)), "sample": np.asarray(samples)}

    def fill(rec):
        for case, (mean, std) in tqdm(preds.items(), desc="reconstruction.rrd", unit="case"):
            for c in range(layout.DIM):
                base = reconstruction_entity(case, c, "x").rsplit("/", 1)[0]
                _band(rec, base, idx, truth[:, c], mean[:, c], std[:, c], label=layout.CHANNELS[c], gaps="sample")

    return save(path, reconstruction_blueprint(list(masks), norm), fill, "reconstruction", recording_id)


# --- prediction -------------------------------------------------------------------------

def write_prediction(path, one: pd.DataFrame, multi: pd.DataFrame, recording_id: str, every: int = 1) -> dict:
    sources = list(dict.fromkeys(list(one["source"].astype(str)) + list(multi["source"].astype(str))))

    def fill(rec):
        for src in tqdm(sources, desc="prediction.rrd", unit="source"):
            d = one[one["source"].astype(str) == src].sort_values("sample")
            idx = {"sample": d["sample"].to_numpy()}
            for v in I.V:
                m, s = d[f"mean.{v}"].to_numpy(float), d[f"std.{v}"].to_numpy(float)
                _band(rec, f"prediction/one_step/{src}/{v}", idx, d[f"true.{v}"].to_numpy(float), m, s, label=v,
                      gaps="sample")  # the held-out segments: no line across the samples between them
            dm = multi[multi["source"].astype(str) == src]
            starts = np.sort(dm["start"].unique())[::every]
            for eye in I.EYES:
                _image_border(rec, f"prediction/multi_step/{src}/{eye}/image")
            for start, g in dm[dm["start"].isin(starts)].groupby("start", sort=True):
                g = g.sort_values("step")
                rec.set_time("start", sequence=int(start))
                rec.set_time("sample", sequence=int(start))  # on the one-step series' timeline too
                for eye, (x, y) in I.EYES.items():
                    base = f"prediction/multi_step/{src}/{eye}"
                    rec.log(f"{base}/true", rr.LineStrips2D([g[[f"true.{x}", f"true.{y}"]].to_numpy(float)],
                                                            colors=[STYLE["true"][0]]))
                    mean = g[[f"mean.{x}", f"mean.{y}"]].to_numpy(float)
                    rec.log(f"{base}/mean", rr.LineStrips2D([mean], colors=[STYLE["mean"][0]]))
                    std = 0.5 * (g[f"std.{x}"].to_numpy(float) + g[f"std.{y}"].to_numpy(float))
                    rec.log(f"{base}/std", rr.Points2D(mean, radii=std, colors=[[*STYLE["upper"][0], 90]]))

    views = []
    for src in sources:
        views.append(rrb.Vertical(
            rrb.Horizontal(*[rrb.Spatial2DView(origin=f"prediction/multi_step/{src}/{eye}", name=f"{src}: {I.EYE_NAMES[eye]} eye, rollout",
                                               visual_bounds=_image_bounds()) for eye in I.EYES]),
            rrb.Grid(*[series_view(f"prediction/one_step/{src}/{v}", f"{src}: one step, {v} (px; {BAND_KEY})")
                       for v in I.V], grid_columns=2),
            name=src))
    return save(path, rrb.Blueprint(rrb.Tabs(*views)), fill, "prediction", recording_id)


# --- imitation --------------------------------------------------------------------------

def replay_links(q_deg: np.ndarray, links) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The recorded joint angles (T x 4, layout.JOINTS order, deg) replayed through the iCub
    model in PyBullet DIRECT: link -> (T x 3 positions, T x 3 x 3 rotations), world frame."""
    import pybullet as p

    from pipeline.simulation.robot import Robot

    client = p.connect(p.DIRECT)
    try:
        robot = Robot(client, rigid_body=True)
        unknown = [l for l in links if l not in robot.link]
        if unknown:
            raise DataError("report.arm_links", f"the iCub model has no link '{unknown[0]}'", column=unknown[0])
        out = {l: (np.empty((len(q_deg), 3)), np.empty((len(q_deg), 3, 3))) for l in links}
        for i, q in enumerate(q_deg):
            robot.reset_pose(dict(zip(layout.JOINTS, map(float, q))))
            for l in links:
                pos, rot = robot.link_pose(robot.link[l])
                out[l][0][i], out[l][1][i] = pos, rot
        return out
    finally:
        p.disconnect(client)


def _link_geometry(links, meshes: bool) -> dict:
    if not meshes:
        return {}
    from pipeline.simulation.robot import link_mesh

    out = {}
    for l in links:
        try:
            out[l] = link_mesh(l)
        except (StopIteration, AttributeError, ValueError, OSError):
            log.warning("link %s: no usable visual mesh, drawn as axes only", l)
    return out


def _step_of(times: np.ndarray, steps: np.ndarray, t: float) -> int:
    """The last step at or before time t (the first if t is before every step)."""
    i = int(np.searchsorted(times, t, side="right")) - 1
    return int(steps[max(i, 0)])


def write_imitation(path, traj: pd.DataFrame, notes: pd.DataFrame | None, links, recording_id: str,
                    meshes: bool = True, backgrounds: Backgrounds | None = None) -> dict:
    """``backgrounds``: the babbling's eye images behind the paths (``babbling_backgrounds``);
    None: the eye views are blank, and their names say so."""
    geometry = _link_geometry(links, meshes)
    runs = [(key, g.sort_values("step")) for key, g in traj.groupby(["target", "controller"], sort=False)]
    targets = list(dict.fromkeys(traj["target"].astype(str)))
    drawn = _target_runs(runs)
    poses = _replay_runs(runs, links)

    def fill(rec):
        for target in targets:  # the simulation's world frame: z up (pipeline/simulation)
            rec.log(f"imitation/{target}", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for r, ((target, ctrl), g) in enumerate(tqdm(runs, desc="imitation.rrd", unit="run")):
            _log_run(rec, target, ctrl, g, drawn[target] == ctrl, poses[r], links, geometry, notes, backgrounds)

    return save(path, imitation_blueprint(runs, targets, notes, backgrounds), fill, "imitation", recording_id)


@dataclass
class Backgrounds:
    """The eye images behind the imitation's paths: per target, the babbling frame nearest in
    joint angles to each step of one run (the imitation loop keeps no image; the babbling saw
    the same scene from the same eyes)."""

    controller: dict[str, str]  # target -> the run whose steps the images follow
    samples: dict[str, np.ndarray]  # target -> the babbling sample shown at each step of that run
    q_deg: dict[str, float]  # target -> median joint-angle distance (deg) of those frames to the run
    hand_px: dict[str, dict[str, float]]  # target -> eye (L, R) -> median hand offset (px), frame vs run, truths
    images: dict[str, dict[int, bytes]]  # eye (L, R) -> sample -> JPEG


BACKGROUND_RUN = "model"  # the paper's method: its run's steps pick the frames (the longest run without it)


def babbling_backgrounds(traj: pd.DataFrame, frames: pd.DataFrame, mcap, jpeg_quality: int = 80,
                         frames_path="frames") -> Backgrounds:
    """For each target, the nearest babbling frame (Euclidean distance over the four joint
    angles, deg) to every step of the model's run, and those frames' eye images from the
    capture ``mcap`` (JPEG). ``frames``: the babbling's frames table (sample, q.*, v_true.*)."""
    import cv2

    from pipeline.perception import recording as R

    missing = [c for c in BACKGROUND_COLUMNS if c not in frames.columns]
    if missing:
        raise DataError(frames_path, f"no column '{missing[0]}': the backgrounds need the babbling's joint angles",
                        column=missing[0])
    fq = frames[[f"q.{j}" for j in layout.JOINTS]].to_numpy(np.float64)
    ok = np.isfinite(fq).all(1)
    fq, fv = fq[ok], frames[[f"v_true.{v}" for v in I.V]].to_numpy(np.float64)[ok]
    fsample = frames["sample"].to_numpy(np.int64)[ok]
    if not len(fq):
        raise DataError(frames_path, "no frame with all four joint angles", column="q")
    out = Backgrounds({}, {}, {}, {}, {e: {} for e in I.EYES})
    for (target, ctrl), g in _background_runs(traj).items():
        q = g[[f"q.{j}" for j in layout.JOINTS]].to_numpy(np.float64)
        d = np.linalg.norm(q[:, None, :] - fq[None, :, :], axis=2)
        near = np.argmin(np.where(np.isnan(d), np.inf, d), axis=1)
        out.controller[target], out.samples[target] = ctrl, fsample[near]
        out.q_deg[target] = float(np.nanmedian(d[np.arange(len(q)), near]))
        off = fv[near] - g[[f"v_true.{v}" for v in I.V]].to_numpy(np.float64)
        out.hand_px[target] = {eye: float(np.nanmedian(np.hypot(off[:, 2 * i], off[:, 2 * i + 1])))
                               for i, eye in enumerate(I.EYES)}
    wanted = set(int(s) for v in out.samples.values() for s in v)
    info = R.babble_info(R.check(mcap, topics=[R.image_topic(e) for e in R.EYES])["metadata"])
    fps = float(info["sample_rate"] or 4.0)
    for eye in R.EYES:
        side = R.SIDE[eye]
        for t_ns, img in R.iter_images(mcap, eye):
            sample = int(np.rint(t_ns * fps / 1e9))
            if sample in wanted:
                _, jpg = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
                out.images[side][sample] = jpg.tobytes()
            if sample >= max(wanted):
                break
        lacking = sorted(wanted - set(out.images[side]))
        if lacking:
            raise DataError(mcap, f"no {eye} eye image for babbling sample {lacking[0]} ({len(lacking)} of the "
                                  f"{len(wanted)} frames nearest the imitation runs): the frames table "
                                  f"{frames_path} is not the tracking of this capture", column=R.image_topic(eye))
    return out


BACKGROUND_COLUMNS = ["sample"] + [f"q.{j}" for j in layout.JOINTS] + [f"v_true.{v}" for v in I.V]


def background_frames(path) -> pd.DataFrame:
    """The babbling frames table's columns the backgrounds need (a missing one is named)."""
    from pipeline.dataset.tables import read_table

    return read_table(path, BACKGROUND_COLUMNS, "frames")[0]


def _background_runs(traj: pd.DataFrame) -> dict:
    """(target, controller) -> the run (rows in step order) whose steps pick the backgrounds:
    the model's run of each target, else its longest run."""
    out = {}
    for target, t in traj.groupby("target", sort=False):
        by = {str(c): g.sort_values("step") for c, g in t.groupby("controller", sort=False)}
        ctrl = BACKGROUND_RUN if BACKGROUND_RUN in by else max(by, key=lambda c: len(by[c]))
        out[(str(target), ctrl)] = by[ctrl]
    return out


def background_name(backgrounds: Backgrounds | None, target: str, eye: str) -> str:
    """What the eye view's image is, in the view's name."""
    if backgrounds is None or target not in backgrounds.controller:
        return "paths only, no image (blank: the imitation keeps no camera image)"
    ctrl = backgrounds.controller[target]
    return (f"image: the babbling frame nearest in joint angles to each step of the {I.controller_label(ctrl)} "
            f"run (median {backgrounds.q_deg[target]:.1f} deg, hand {backgrounds.hand_px[target][eye]:.1f} px off)")


def _target_runs(runs) -> dict:
    """target -> the controller whose run draws the target: its longest (a run may stop early)."""
    longest: dict = {}
    for (target, ctrl), g in runs:
        if len(g) > longest.get(target, (None, 0))[1]:
            longest[target] = (ctrl, len(g))
    return {target: ctrl for target, (ctrl, _) in longest.items()}


def _replay_runs(runs, links) -> list[dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Per run, link -> (positions, rotations) per step: every run's q replayed in one PyBullet
    client (loading the iCub costs more than the replay)."""
    q_all = np.concatenate([g[[f"q.{j}" for j in layout.JOINTS]].to_numpy(float) for _, g in runs])
    poses_all = replay_links(q_all, links)
    bounds = np.cumsum([0] + [len(g) for _, g in runs])
    return [{l: (pos[bounds[r]:bounds[r + 1]], rot[bounds[r]:bounds[r + 1]]) for l, (pos, rot) in poses_all.items()}
            for r in range(len(runs))]


def _log_run(rec, target, ctrl, g: pd.DataFrame, draw_target: bool, poses, links, geometry, notes,
             backgrounds: Backgrounds | None = None) -> None:
    """One controller's run on one target: its v series, its path in both eyes (over the
    babbling's nearest frames, if this run picks them), the arm, the keys."""
    steps = g["step"].to_numpy(np.int64)
    idx = {"step": steps, "time": g["time"].to_numpy(float)}
    colour = list(I.controller_colour(ctrl))
    label = I.controller_label(ctrl)
    base = f"imitation/{target}/{ctrl}"
    _run_series(rec, base, g, idx, colour, label)
    for eye, xy in I.EYES.items():
        _run_eye(rec, f"imitation/{target}/{eye}", ctrl, g, xy, idx, colour, draw_target)
        if backgrounds is not None and backgrounds.controller.get(str(target)) == str(ctrl):
            _run_background(rec, f"imitation/{target}/{eye}/background", idx, backgrounds.samples[str(target)],
                            backgrounds.images[eye])
    _run_arm(rec, base, idx, poses, links, geometry, colour)
    if notes is not None:
        _run_keys(rec, base, notes, target, ctrl, idx, label)


def _run_series(rec, base: str, g: pd.DataFrame, idx: dict, colour, label: str) -> None:
    for v in I.V:
        _style(rec, f"{base}/v/{v}/target", "target", f"target ({label} run)")
        _scalars(rec, f"{base}/v/{v}/target", idx, g[f"target.v.{v}"].to_numpy(float))
        rec.log(f"{base}/v/{v}/executed", rr.SeriesLines(colors=[colour], names=[f"{label} executed"]), static=True)
        _scalars(rec, f"{base}/v/{v}/executed", idx, g[f"v.{v}"].to_numpy(float))
        rec.log(f"{base}/v/{v}/true", rr.SeriesLines(colors=[colour], widths=[0.7], names=[f"{label} true"]), static=True)
        _scalars(rec, f"{base}/v/{v}/true", idx, g[f"v_true.{v}"].to_numpy(float))


def _now(points: np.ndarray, k: int) -> np.ndarray:
    """Row k as one point, or no point where it is not finite."""
    return points[k:k + 1] if np.isfinite(points[k]).all() else np.empty((0, 2))


def _run_eye(rec, img: str, ctrl, g: pd.DataFrame, xy, idx: dict, colour, draw_target: bool) -> None:
    """The run's path in one eye's image and a point per step (the target's too, if this run draws it)."""
    x, y = xy
    _image_border(rec, f"{img}/image")
    tgt = g[[f"target.v.{x}", f"target.v.{y}"]].to_numpy(float)
    exe = g[[f"v.{x}", f"v.{y}"]].to_numpy(float)
    if draw_target:
        rec.log(f"{img}/target/path", rr.LineStrips2D([tgt[np.isfinite(tgt).all(1)]], colors=[TARGET_COLOUR]), static=True)
    rec.log(f"{img}/{ctrl}/path", rr.LineStrips2D([exe[np.isfinite(exe).all(1)]], colors=[colour]), static=True)
    for k, s in enumerate(idx["step"]):
        rec.set_time("step", sequence=int(s))
        rec.set_time("time", duration=float(idx["time"][k]))
        if draw_target:
            rec.log(f"{img}/target/now", rr.Points2D(_now(tgt, k), colors=[TARGET_COLOUR], radii=[3.0]))
        rec.log(f"{img}/{ctrl}/now", rr.Points2D(_now(exe, k), colors=[colour], radii=[3.0]))


def _run_background(rec, entity: str, idx: dict, samples: np.ndarray, images: dict[int, bytes]) -> None:
    """The babbling frame of each step, logged where it changes (the viewer shows the latest)."""
    last = None
    for k, s in enumerate(samples):
        if s == last:
            continue
        last = s
        rec.set_time("step", sequence=int(idx["step"][k]))
        rec.set_time("time", duration=float(idx["time"][k]))
        rec.log(entity, rr.EncodedImage(contents=images[int(s)], media_type="image/jpeg"))


def _run_arm(rec, base: str, idx: dict, poses, links, geometry: dict, colour) -> None:
    """The hand's 3D path and a transform per link and step (its mesh below it)."""
    from pipeline.simulation.robot import HAND_LINK

    hand = poses[HAND_LINK if HAND_LINK in poses else links[-1]][0]
    rec.log(f"{base}/arm/path", rr.LineStrips3D([hand], colors=[colour], radii=[0.002]), static=True)
    for l in links:
        ent = f"{base}/arm/{l}"
        if l in geometry:
            verts, tris = geometry[l]
            rec.log(f"{ent}/mesh", rr.Mesh3D(vertex_positions=verts, triangle_indices=tris,
                                              albedo_factor=[*colour, 255]), static=True)
        rec.log(ent, rr.TransformAxes3D(0.03), static=True)
        pos, rot = poses[l]
        rec.send_columns(ent, indexes=[rr.TimeColumn("step", sequence=idx["step"]),
                                       rr.TimeColumn("time", duration=idx["time"])],
                         columns=rr.Transform3D.columns(translation=pos, mat3x3=rot))


def _run_keys(rec, base: str, notes: pd.DataFrame, target, ctrl, idx: dict, label: str) -> None:
    """The notes the run played, as text at the step of each note-on."""
    n = notes[(notes["target"].astype(str) == str(target)) & (notes["controller"].astype(str) == str(ctrl))]
    for _, row in n.sort_values("time").iterrows():
        rec.set_time("step", sequence=_step_of(idx["time"], idx["step"], float(row["time"])))
        rec.set_time("time", duration=float(row["time"]))
        rec.log(f"{base}/keys", rr.TextLog(f"{label}: note {int(row['note'])} (velocity {float(row['velocity']):g})"))


IMITATION_KEY = "grey: target, a colour per controller as in the eye views, thin: ground truth"


def imitation_blueprint(runs, targets, notes: pd.DataFrame | None, backgrounds: Backgrounds | None = None) -> rrb.Blueprint:
    """A tab per target: both eyes' images (the babbling's nearest frames behind the paths, or
    blank, as the view's name says) and the arm in 3D above, the v series (and the keys
    played, where a run played a note) below."""
    controllers = {t: list(dict.fromkeys(str(c) for (tt, c), _ in runs if tt == t)) for t in targets}
    played = set() if notes is None else set(notes["target"].astype(str))
    tabs = []
    for target in targets:
        # rerun's queries have no '*' inside a path: one rule per controller
        each = lambda tail: [f"+ $origin/{ctrl}/{tail}" for ctrl in controllers[target]]  # noqa: E731
        series = rrb.Grid(*[series_view(f"imitation/{target}", f"{target}: {v} (px; {IMITATION_KEY})",
                                        contents=each(f"v/{v}/**")) for v in I.V], grid_columns=2)
        below = (rrb.Horizontal(series, rrb.TextLogView(origin=f"imitation/{target}", name=f"{target}: keys played",
                                                        contents=each("keys")), column_shares=[3, 1])
                 if str(target) in played else series)  # no keys view where no run played a note
        tabs.append(rrb.Vertical(
            rrb.Horizontal(
                *[rrb.Spatial2DView(origin=f"imitation/{target}/{eye}",
                                    name=f"{target}: {I.EYE_NAMES[eye]} eye; {background_name(backgrounds, target, eye)}",
                                    visual_bounds=_image_bounds()) for eye in I.EYES],
                rrb.Spatial3DView(origin=f"imitation/{target}", name=f"{target}: arm (replayed q)",
                                  contents=each("arm/**"))),
            below,
            name=target))
    return rrb.Blueprint(rrb.Tabs(*tabs))


# --- tracking ---------------------------------------------------------------------------

def write_tracking(path, mcap, frames: pd.DataFrame, samples: int, recording_id: str, jpeg_quality: int = 80,
                   frames_path="frames") -> dict:
    import cv2

    from pipeline.perception import recording as R

    info = R.babble_info(R.check(mcap, topics=[R.image_topic(e) for e in R.EYES])["metadata"])
    fps = float(info["sample_rate"] or 4.0)
    frames = frames.set_index("sample")
    sides = {eye: R.SIDE[eye] for eye in R.EYES}

    def fill(rec):
        for eye, side in sides.items():
            x, y = I.EYES[side]
            base = f"tracking/{side}"
            rec.log(f"{base}/error_px", rr.SeriesLines(colors=[EYE_COLOUR[side]], names=[f"{eye} eye"]), static=True)
            n = 0
            for t_ns, img in tqdm(R.iter_images(mcap, eye), desc=f"tracking.rrd {eye}", unit="frame", total=samples):
                sample = int(np.rint(t_ns * fps / 1e9))
                if n >= samples:
                    break
                n += 1
                rec.set_time("sample", sequence=sample)
                rec.set_time("time", duration=t_ns / 1e9)
                ok, jpg = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
                rec.log(f"{base}/image", rr.EncodedImage(contents=jpg.tobytes(), media_type="image/jpeg"))
                if sample not in frames.index:
                    raise DataError(frames_path, f"no row for sample {sample} (image at {t_ns} ns, {eye} eye, in {mcap}): "
                                                 f"the table is not the tracking of this recording", column="sample")
                row = frames.loc[sample]
                tr = np.array([row[f"v.{x}"], row[f"v.{y}"]], dtype=float)
                tru = np.array([row[f"v_true.{x}"], row[f"v_true.{y}"]], dtype=float)
                rec.log(f"{base}/tracked", rr.Points2D(tr[None] if np.isfinite(tr).all() else np.empty((0, 2)),
                                                       colors=[[44, 160, 44]], radii=[3.0], labels=["tracked"]))
                rec.log(f"{base}/true", rr.Points2D(tru[None] if np.isfinite(tru).all() else np.empty((0, 2)),
                                                    colors=[[214, 39, 40]], radii=[2.0], labels=["true"]))
                if np.isfinite(tr).all() and np.isfinite(tru).all():
                    rec.log(f"{base}/error_px", rr.Scalars(float(np.hypot(*(tr - tru)))))
                else:  # the hand lost: a hole in the line, not a line across
                    rec.log(f"{base}/error_px", rr.Clear(recursive=False))
            if n == 0:
                raise DataError(mcap, f"topic '{R.image_topic(eye)}' has no image", column=R.image_topic(eye))

    bp = rrb.Blueprint(rrb.Vertical(
        rrb.Horizontal(*[rrb.Spatial2DView(origin=f"tracking/{s}", name=f"{e} eye: tracked (green), true (red)",
                                           contents=[f"+ tracking/{s}/image", f"+ tracking/{s}/tracked", f"+ tracking/{s}/true"])
                         for e, s in sides.items()]),
        series_view("tracking", "tracking error (px): left eye (blue), right eye (orange)",
                    contents=[f"+ $origin/{s}/error_px" for s in sides.values()]),
        row_shares=[3, 1]))
    return save(path, bp, fill, "tracking", recording_id)
