"""Each .rrd written from small inputs, opened with rerun's own reader (rerun.chunk.RrdReader):
entity paths, row counts, timelines, values and the default blueprint."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from pipeline import layout, params as P
from pipeline.cli import main
from pipeline.dataset import tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.errors import DataError
from pipeline.models import load_checkpoint
from pipeline.report import inputs as I, recordings as RC
from tests.report import rrd
from tests.report.conftest import N_ROWS, imitation_tables, prediction_tables, write

CASES = ("complete", "vision_only")


def scalars(path, entity) -> np.ndarray:
    """The Scalars logged at ``entity``, in row order, read with rerun's reader."""
    out = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            if "Scalars:scalars" in batch.schema.names:  # not the Clears that break the line
                out += [v[0] for v in batch.column("Scalars:scalars").to_pylist()]
    return np.array(out)


@pytest.fixture(scope="module")
def reconstruction(small, tmp_path_factory):
    out = tmp_path_factory.mktemp("rrd") / "reconstruction.rrd"
    rc = main(["record", "reconstruction", "--params", str(small["params"]), "--test", str(small["test"]),
               "--model", str(small["model"]), "--normalisation", str(small["norm"]), "--out", str(out)])
    assert rc == 0
    return out


def test_reconstruction_has_every_channel_true_mean_and_band(reconstruction):
    c = rrd.read(reconstruction)
    expected = {RC.reconstruction_entity(case, col, s) for case in CASES for col in range(layout.DIM) for s in RC.SERIES}
    assert set(c.rows) == expected
    assert len(expected) == 2 * 28 * 4
    assert all(n == N_ROWS for n in c.rows.values())
    assert c.timelines["reconstruction/complete/q_t/shoulder_pitch/mean"] == {"step", "sample"}
    assert "reconstruction/vision_only/v_prev/y_R/upper" in expected


def test_reconstruction_values_are_physical_and_the_band_is_symmetric(small, reconstruction):
    rows, _, _ = tables.read_complete(small["test"])
    norm = Normalisation.load(small["norm"])
    col = layout.channel_index("q_t.elbow")
    true = scalars(reconstruction, "reconstruction/complete/q_t/elbow/true")
    np.testing.assert_allclose(true, norm.denormalise(rows)[:, col], rtol=1e-6)
    mean, up, lo = (scalars(reconstruction, f"reconstruction/vision_only/q_t/elbow/{s}") for s in ("mean", "upper", "lower"))
    assert (up > mean).all() and (lo < mean).all()
    np.testing.assert_allclose(up - mean, mean - lo, rtol=1e-6)
    model, _ = load_checkpoint(small["model"])
    from pipeline.report.series import reconstruct_cases

    prm = P.load(small["params"])
    m, s = reconstruct_cases(model, rows, {"vision_only": prm.case_masks["vision_only"]}, norm)["vision_only"]
    np.testing.assert_allclose(mean, m[:, col], rtol=1e-5)
    np.testing.assert_allclose(up - mean, s[:, col], rtol=1e-4)


def test_reconstruction_blueprint_opens_on_the_t_channels_of_each_case(reconstruction):
    c = rrd.read(reconstruction)
    assert c.blueprints == 1
    origins = {(kind, origin) for kind, _, origin in c.views}
    for case in CASES:
        for b in layout.BLOCKS.values():
            if b.time == "t":
                for name in layout.CHANNELS[b.start:b.stop]:
                    assert ("TimeSeries", f"reconstruction/{case}/{name.replace('.', '/')}") in origins


@pytest.fixture(scope="module")
def prediction(tmp_path_factory):
    d = tmp_path_factory.mktemp("rrd_prediction")
    one, multi = prediction_tables(sources=("self", "piano_human"), n=6, starts=3, horizon=4)
    out = d / "prediction.rrd"
    rc = main(["record", "prediction", "--params", "params.yaml", "--one-step", write(d / "one.parquet", one),
               "--multi-step", write(d / "multi.parquet", multi), "--out", str(out)])
    assert rc == 0
    return out, one


def test_prediction_recording(prediction):
    out, one = prediction
    c = rrd.read(out)
    for src in ("self", "piano_human"):
        for v in I.V:
            for s in RC.SERIES:
                assert c.rows[f"prediction/one_step/{src}/{v}/{s}"] == 6
        for eye in ("L", "R"):
            for s in ("true", "mean", "std"):
                assert c.rows[f"prediction/multi_step/{src}/{eye}/{s}"] == 3  # one rollout per start
            assert c.timelines[f"prediction/multi_step/{src}/{eye}/mean"] == {"start", "sample"}
    assert ("2D", "prediction/multi_step/piano_human/R") in {(k, o) for k, _, o in c.views}
    got = scalars(out, "prediction/one_step/self/x_L/upper")
    d = one[one["source"] == "self"].sort_values("sample")
    np.testing.assert_allclose(got, d["mean.x_L"] + d["std.x_L"])


def test_prediction_every_nth_start(tmp_path):
    one, multi = prediction_tables(sources=("self",), starts=5)
    info = RC.write_prediction(tmp_path / "p.rrd", one, multi, "prediction-test", every=2)
    assert info["bytes"] > 0
    assert rrd.read(tmp_path / "p.rrd").rows["prediction/multi_step/self/L/true"] == 3  # starts 0, 2, 4


def record_imitation(d, traj, notes, background=("", "")):
    """imitation.rrd of the tables; ``background``: (capture, frames table) behind the eye
    views, ('', '') for none."""
    out = d / "imitation.rrd"
    rc = main(["record", "imitation", "--params", "params.yaml", "--trajectories", write(d / "t.parquet", traj),
               "--notes", write(d / "n.parquet", notes), "--mcap", str(background[0]), "--frames", str(background[1]),
               "--out", str(out)])
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def imitation(tmp_path_factory):
    traj, notes = imitation_tables(targets=("babbling_0", "piano_human"), steps=4)
    return record_imitation(tmp_path_factory.mktemp("rrd_imitation"), traj, notes)


def test_imitation_recording_replays_the_arm(imitation):
    c = rrd.read(imitation)
    links = ("r_shoulder_3", "r_elbow_1", "r_forearm", "r_wrist_1", "r_hand")
    for target in ("babbling_0", "piano_human"):
        for eye in ("L", "R"):
            assert c.rows[f"imitation/{target}/{eye}/target/now"] == 4  # drawn once, not per controller
            for ctrl in ("model", "cartesian"):
                assert c.rows[f"imitation/{target}/{eye}/{ctrl}/now"] == 4
        for ctrl in ("model", "cartesian"):
            for v in I.V:
                for s in ("target", "executed", "true"):
                    assert c.rows[f"imitation/{target}/{ctrl}/v/{v}/{s}"] == 4
            for link in links:
                ent = f"imitation/{target}/{ctrl}/arm/{link}"
                assert c.rows[ent] == 4 and "Transform3D:translation" in c.components[ent]
                assert f"{ent}/mesh" in c.static and "Mesh3D:vertex_positions" in c.components[f"{ent}/mesh"]
    assert c.rows["imitation/babbling_0/model/keys"] == 1 and c.rows["imitation/piano_human/cartesian/keys"] == 1
    assert ("3D", "imitation/piano_human") in {(k, o) for k, _, o in c.views}


def test_replayed_hand_moves_with_the_elbow():
    q = np.array([[-35.0, 35.0, 0.0, 50.0], [-35.0, 35.0, 0.0, 80.0], [-35.0, 35.0, 0.0, 50.0]])
    poses = RC.replay_links(q, ["r_hand", "r_shoulder_3"])
    hand, shoulder = poses["r_hand"][0], poses["r_shoulder_3"][0]
    assert np.linalg.norm(hand[1] - hand[0]) > 0.02  # 30 deg of elbow moves the hand by centimetres
    np.testing.assert_allclose(hand[2], hand[0], atol=1e-9)  # the same q gives the same pose
    np.testing.assert_allclose(shoulder[1], shoulder[0], atol=1e-9)  # the elbow does not move the shoulder
    np.testing.assert_allclose(poses["r_hand"][1][0] @ poses["r_hand"][1][0].T, np.eye(3), atol=1e-6)


def test_unknown_link_is_an_error():
    with pytest.raises(DataError, match="no link 'r_tail'"):
        RC.replay_links(np.zeros((1, 4)), ["r_tail"])


@pytest.fixture(scope="module")
def tracking(short_capture, tmp_path_factory):
    d = tmp_path_factory.mktemp("rrd_tracking")
    out = d / "tracking.rrd"
    params = d / "params.yaml"
    params.write_text("cases:\n  complete:\n    present: [q_t]\nreport:\n  reconstruction_cases: [complete]\n  tracking_samples: 5\n")
    rc = main(["record", "tracking", "--params", str(params), "--mcap", str(short_capture["mcap"]),
               "--frames", str(short_capture["frames"]), "--out", str(out)])
    assert rc == 0
    return out


def test_tracking_recording(tracking):
    c = rrd.read(tracking)
    for side in ("L", "R"):
        assert c.rows[f"tracking/{side}/image"] == 5
        assert "EncodedImage:blob" in c.components[f"tracking/{side}/image"]
        assert c.rows[f"tracking/{side}/tracked"] == 5 and c.rows[f"tracking/{side}/true"] == 5
        assert c.timelines[f"tracking/{side}/image"] == {"sample", "time"}
    assert {o for _, _, o in c.views} >= {"tracking/L", "tracking/R"}


def test_camera_size_matches_the_simulation():
    from pipeline.simulation.cameras import HEIGHT, WIDTH

    assert (RC.WIDTH, RC.HEIGHT) == (WIDTH, HEIGHT)


def test_missing_column_names_it(tmp_path):
    one, multi = prediction_tables()
    path = write(tmp_path / "one.parquet", one.drop(columns=["std.y_R"]))
    with pytest.raises(DataError, match="std.y_R"):
        I.prediction_one_step(path)
    traj, _ = imitation_tables()
    path = write(tmp_path / "t.parquet", traj.drop(columns=["q.elbow"]))
    assert main(["record", "imitation", "--params", "params.yaml", "--trajectories", path, "--notes", "",
                 "--out", str(tmp_path / "x.rrd")]) == 2
    assert not (tmp_path / "x.rrd").exists()
    traj, _ = imitation_tables()
    frames = write(tmp_path / "f.parquet", pd.DataFrame({"sample": [0, 1], **{f"v_true.{v}": [1.0, 2.0] for v in I.V}}))
    with pytest.raises(DataError, match="q.shoulder_pitch"):
        RC.background_frames(frames)


def test_a_damaged_recording_is_a_data_error(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording")
    with pytest.raises(DataError, match="bad.rrd"):
        rrd.read(bad)


# --- every view shows data; channels apart; ids ------------------------------------------

KINDS = ("reconstruction", "prediction", "imitation", "tracking")


@pytest.fixture(scope="module")
def recordings(reconstruction, prediction, imitation, tracking):
    return {"reconstruction": reconstruction, "prediction": prediction[0], "imitation": imitation, "tracking": tracking}


@pytest.mark.parametrize("kind", KINDS)
def test_every_view_selects_entities_with_data_it_draws(recordings, kind):
    c = rrd.read(recordings[kind])
    assert c.views
    empty = [view for view in c.views if not c.selected(view)]
    assert not empty, f"{kind}: views that select nothing: {empty}"


@pytest.mark.parametrize("kind", KINDS)
def test_one_timeline_shows_every_view_change_over_time(recordings, kind):
    """Each view selects data logged over time (not only a static frame), and one timeline
    holds data of every view: the viewer shows them all at once on it."""
    c = rrd.read(recordings[kind])
    common = None
    for view in c.views:
        timed = [e for e in c.selected(view) if e in c.rows]
        assert timed, f"{kind}: {view} selects static data only"
        lines = set().union(*(c.timelines[e] for e in timed))
        common = lines if common is None else common & lines
    assert common, f"{kind}: no timeline on which every view has data"


def test_imitation_views_select_both_controllers(imitation):
    c = rrd.read(imitation)
    for kind, name, origin in c.views:
        chosen = c.selected((kind, name, origin))
        if kind == "3D":
            assert {e.split("/")[2] for e in chosen} == {"model", "cartesian"}
            assert f"{origin}/model/arm/r_hand/mesh" in chosen
        if kind == "TimeSeries":
            v = name.split(": ")[1].split()[0]
            assert chosen == {f"{origin}/{ctrl}/v/{v}/{s}" for ctrl in ("model", "cartesian")
                              for s in ("target", "executed", "true")}
        if kind == "TextLog":
            assert chosen == {f"{origin}/model/keys", f"{origin}/cartesian/keys"} & c.entities


def test_a_target_without_notes_has_no_keys_view(tmp_path):
    traj, notes = imitation_tables(targets=("babbling_0", "piano_human"), steps=4)
    out = record_imitation(tmp_path, traj, notes[notes["target"] == "piano_human"])
    c = rrd.read(out)
    logs = [name for kind, name, _ in c.views if kind == "TextLog"]
    assert logs == ["piano_human: keys played"]
    assert all(c.selected(view) for view in c.views)


def test_tracking_error_plot_has_both_eyes_apart(tracking):
    c = rrd.read(tracking)
    (view,) = [v for v in c.views if v[0] == "TimeSeries"]
    assert c.selected(view) == {"tracking/L/error_px", "tracking/R/error_px"}
    assert series_names(tracking, "tracking/L/error_px") == ["left eye"]
    assert series_names(tracking, "tracking/R/error_px") == ["right eye"]


def series_names(path, entity) -> list:
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") == entity and chunk.is_static:
            batch = chunk.to_record_batch()
            if "SeriesLines:names" in batch.schema.names:
                return batch.column("SeriesLines:names").to_pylist()[0]
    return []


def test_reconstruction_has_a_panel_per_channel_and_names_each_line(reconstruction):
    c = rrd.read(reconstruction)
    views = [v for v in c.views if v[0] == "TimeSeries"]
    at_t = [ch for b in layout.BLOCKS.values() if b.time == "t" for ch in layout.CHANNELS[b.start:b.stop]]
    assert len(views) == len(CASES) * len(at_t)
    for view in views:
        chosen = c.selected(view)
        assert len(chosen) == 4 and len({e.rsplit("/", 1)[0] for e in chosen}) == 1  # one channel's 4 series
    assert series_names(reconstruction, "reconstruction/complete/q_t/elbow/mean") == ["q_t.elbow mean"]
    assert series_names(reconstruction, "reconstruction/complete/q_t/shoulder_roll/true") == ["q_t.shoulder_roll true"]


def test_one_application_id_per_kind_and_recording_ids_from_the_inputs(recordings, tmp_path):
    read = {k: rrd.read(p) for k, p in recordings.items()}
    assert {k: c.application_id for k, c in read.items()} == {k: RC.application_id(k) for k in KINDS}
    assert len({c.recording_id for c in read.values()}) == len(KINDS)
    assert all(c.recording_id.startswith(f"{k}-") for k, c in read.items())
    # the same inputs give the same id; one changed note gives another
    traj, notes = imitation_tables(targets=("babbling_0", "piano_human"), steps=4)
    same = rrd.read(record_imitation(tmp_path, traj, notes)).recording_id
    assert same == read["imitation"].recording_id
    notes.loc[0, "velocity"] = 91
    other = tmp_path / "other"
    other.mkdir()
    assert rrd.read(record_imitation(other, traj, notes)).recording_id != same


@pytest.mark.parametrize("queries, origin, expected", [
    (["+ $origin/**"], "a", {"a", "a/b", "a/b/c"}),
    (["+ a/b"], "", {"a/b"}),
    (["+ a/**", "- a/b/**", "+ a/b/c"], "", {"a", "a/b/c", "x/a"} - {"x/a"}),
    (["+ a/**", "- a"], "", {"a/b", "a/b/c"}),
    (["+ a/b/**", "- a/b/**"], "", set()),  # equal specificity: the last wins
    (["- a/b/**", "+ a/b/**"], "", {"a/b", "a/b/c"}),
])
def test_query_rules_follow_rerun(queries, origin, expected):
    assert rrd.select(queries, origin, {"a", "a/b", "a/b/c", "x/a"}) == expected


def test_a_star_inside_a_path_is_refused():
    with pytest.raises(ValueError, match="only as a final"):
        rrd.select(["+ imitation/piano_human/*/arm/**"], "", {"imitation/piano_human/model/arm"})


# --- legends, breaks, the imitation's eye images ---------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_no_time_series_legend_covers_a_plot(recordings, kind):
    """rerun draws a legend inside the plot: four series or more cover half of it. Every time
    series view hides its legend, and its name gives the colours."""
    c = rrd.read(recordings[kind])
    views = [v for v in c.views if v[0] == "TimeSeries"]
    assert views
    for view in views:
        assert c.legends.get(view) == {"visible": False}, view
        assert "(" in view[1] and ("black" in view[1] or "grey" in view[1] or "blue" in view[1]), view


def test_breaks_at_missing_values_and_gaps():
    idx = {"sample": np.array([10, 11, 12, 20, 21, 22, 23]), "step": np.arange(7)}
    values = np.array([1.0, 2.0, 3.0, 4.0, np.nan, np.nan, 5.0])
    at = RC.breaks(idx, values, gaps="sample")
    assert [dict((k, list(v)) for k, v in a.items()) for a in at] == [{"sample": [21], "step": [4]}, {"sample": [13]}]
    assert RC.breaks(idx, np.ones(7)) == []  # contiguous steps, nothing missing: one line
    assert RC.breaks({"sample": np.arange(3)}, np.array([np.nan, 1.0, 2.0])) == []  # nothing drawn before


def test_the_one_step_series_break_between_held_out_segments(tmp_path):
    one, multi = prediction_tables(sources=("self",), n=8, starts=2)
    one.loc[one.index[4:], "sample"] += 700  # samples 10-13, then 714-717
    out = tmp_path / "p.rrd"
    RC.write_prediction(out, one, multi, "prediction-gap")
    c = rrd.read(out)
    for s in RC.SERIES:
        assert c.clears[f"prediction/one_step/self/x_L/{s}"] == [{"sample": 14}]  # a hole after sample 13
    np.testing.assert_allclose(scalars(out, "prediction/one_step/self/x_L/true"), one["true.x_L"])  # every value kept


def background_capture(short_capture, tmp_path):
    """The short capture and a frames table with its joint angles (the backgrounds' index)."""
    from pipeline.perception import recording as R

    sig = R.read_signals(short_capture["mcap"])
    fps = float(R.babble_info(R.check(short_capture["mcap"])["metadata"])["sample_rate"])
    df = {"sample": np.rint(sig.time_ns * fps / 1e9).astype(np.int64)}
    for i, j in enumerate(layout.JOINTS):
        df[f"q.{j}"] = sig.q_deg[:, i]
    for eye in R.EYES:
        x, y = I.EYES[R.SIDE[eye]]
        df[f"v_true.{x}"], df[f"v_true.{y}"] = sig.truth[eye]["u"], sig.truth[eye]["v"]
    return short_capture["mcap"], write(tmp_path / "frames_q.parquet", pd.DataFrame(df)), pd.DataFrame(df)


def test_the_imitation_eyes_show_the_babbling_frame_nearest_the_model_run(short_capture, tmp_path):
    import cv2

    mcap, frames_path, frames = background_capture(short_capture, tmp_path)
    traj, notes = imitation_tables(targets=("babbling_0", "piano_human"), steps=4)
    q = frames[[f"q.{j}" for j in layout.JOINTS]].to_numpy(float)
    for k in range(4):  # the model's steps sit near babbling samples 5, 5, 2, 7
        rows = traj["controller"].eq("model") & traj["step"].eq(k + 1)
        traj.loc[rows, [f"q.{j}" for j in layout.JOINTS]] = q[[5, 5, 2, 7][k]] + 0.3
    out = record_imitation(tmp_path, traj, notes, (mcap, frames_path))
    c = rrd.read(out)
    for target in ("babbling_0", "piano_human"):
        for eye in ("L", "R"):
            ent = f"imitation/{target}/{eye}/background"
            assert c.rows[ent] == 3  # samples 5, 2, 7: logged where the frame changes
            assert "EncodedImage:blob" in c.components[ent] and c.timelines[ent] == {"step", "time"}
            (view,) = [v for v in c.views if v[2] == f"imitation/{target}/{eye}"]
            assert ent in c.selected(view)
            assert "babbling frame nearest in joint angles" in view[1] and "model (MVAE loop) run" in view[1]
            assert "median 0.6 deg" in view[1]  # |(0.3, 0.3, 0.3, 0.3)|
    blobs = [b for chunk in RrdReader(out).stream() if chunk.entity_path.lstrip("/") == "imitation/babbling_0/L/background"
             and "EncodedImage:blob" in chunk.to_record_batch().schema.names
             for b in chunk.to_record_batch().column("EncodedImage:blob").to_pylist()]
    img = cv2.imdecode(np.frombuffer(bytes(blobs[0][0]), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (RC.HEIGHT, RC.WIDTH, 3)
    (tmp_path / "blank").mkdir()
    blank = rrd.read(record_imitation(tmp_path / "blank", traj, notes))  # no capture: blank eye views, named so
    assert not any(e.endswith("/background") for e in blank.entities)
    assert all("blank" in name for kind, name, _ in blank.views if kind == "2D")
