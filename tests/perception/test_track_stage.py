"""The track stage on a short real capture: frames table, meta files, scores, bad inputs."""

import json

import numpy as np
import pytest

from pipeline.dataset import frames as frames_table
from pipeline.errors import DataError, ParamError
from pipeline.layout import JOINTS, VISION
from pipeline.perception import config as C, recording as R


def test_stage_writes_frames_meta_and_metrics(tracked):
    paths, rc = tracked
    assert rc == 0
    df, meta = frames_table.read(paths["frames"])
    assert len(df) == 40 and meta["total_frames"] == 40 and meta["fps"] == 4.0
    assert [f"q.{j}" for j in JOINTS] == frames_table.columns("q")
    assert [f"v.{c}" for c in VISION] == frames_table.columns("v")
    info = json.loads((paths["meta"] / "info.json").read_text())
    stats = json.loads((paths["meta"] / "stats.json").read_text())
    assert set(info["features"]) == set(frames_table.FEATURES) == set(stats)
    assert info["features"]["q"]["unit"] == "deg" and info["features"]["v"]["shape"] == [4]
    assert stats["q"]["count"] == [40] * 4
    assert np.array_equal(df["sample"], np.arange(40))
    assert set(np.unique(df["p.touch"])) <= {0, 1}
    assert ((df["s.sound"] == -1) | df["s.sound"].isin(meta["keyboard_notes"])).all()


def test_lost_frames_have_no_position(tracked):
    df, _ = frames_table.read(tracked[0]["frames"])
    for side, (x, y) in (("L", ("v.x_L", "v.y_L")), ("R", ("v.x_R", "v.y_R"))):
        lost = df[f"lost.{side}"].to_numpy()
        assert np.isnan(df.loc[lost, x]).all() and np.isfinite(df.loc[~lost, x]).all()


def test_short_capture_scored_against_ground_truth(tracked):
    m = json.loads(tracked[0]["metrics"].read_text())
    # 40 samples are too few to fit the hand-centre model: v is the blob centroid, scored on every frame
    assert m["centre_model"]["fitted"] is False and m["headline"]["scored_on"] == "every frame"
    for eye in ("left", "right", "overall"):
        assert m[eye]["lost_in_view"] < 0.02
        # against the hand as seen (the renderer's visible-pixel centroid): secondary, the blob's own definition
        assert m[eye]["visible"]["median_px"] <= 1.5 and m[eye]["visible"]["p95_px"] <= 4.0
        # against the mesh centroid (the headline): the forearm hides the wrist end in these first
        # seconds, so the blob centroid is several px off (docs/perception.md)
        assert m[eye]["mesh_centroid"]["median_px"] < 12 and m[eye]["mesh_centroid"]["p95_px"] < 16
        assert m[eye]["blob_centroid"]["median_px"] == m[eye]["mesh_centroid"]["median_px"]
    head = m["overall"]["mesh_centroid"]
    assert m["headline"]["reference"] == m["targets"]["reference"] == "mesh_centroid"
    assert m["headline"]["median_px"] == head["median_px"] and m["headline"]["secondary"]["reference"] == "visible"
    assert m["overall"]["frames_in_view"] > 60
    assert m["meets_targets"] == (head["median_px"] <= 2.0 and head["p95_px"] <= 6.0)


def test_hand_centre_model_fitted_on_the_calibration_part_and_scored_on_the_rest(tracked, tracked_with_model):
    """With the model fitted (a low frame minimum for the short capture), v is the estimated
    hand centre, the model is in the frames' metadata and the headline is on the held-out part."""
    from pipeline.perception import centre

    m = json.loads(tracked_with_model["metrics"].read_text())
    assert m["centre_model"]["fitted"] is True and m["centre_model"]["held_out_samples"] == 10
    assert "held-out" in m["headline"]["scored_on"]
    df, meta = frames_table.read(tracked_with_model["frames"])
    models = centre.from_frames_meta(meta, "centre")
    assert models is not None and centre.from_frames_meta(meta, "centroid") is None
    blob, _ = frames_table.read(tracked[0]["frames"])  # the same capture tracked without a model: the blob centroid
    moved = np.hypot(df["v.x_L"] - blob["v.x_L"], df["v.y_L"] - blob["v.y_L"])
    assert np.nanmedian(moved) > 0.5  # the estimate is not the centroid
    o = m["overall"]
    # fitted on 30 samples, scored on the 10 held out: nearer the mesh centroid than the blob's centroid
    assert o["mesh_centroid"]["frames"] > 10 and o["mesh_centroid"]["median_px"] < o["blob_centroid"]["median_px"]
    assert o["all_frames"]["mesh_centroid"]["frames"] > o["mesh_centroid"]["frames"]


def test_tracker_finds_every_visible_hand_pixel(tracked):
    """The renderer's own count of hand pixels (segmentation) against the tracker's."""
    df, _ = frames_table.read(tracked[0]["frames"])
    sig = R.read_signals(tracked[0]["mcap"])
    for eye in R.EYES:
        found = df[f"hand_pixels.{R.SIDE[eye]}"].to_numpy()
        truth = sig.truth[eye]["hand_pixels"]
        ok = truth > 100
        assert ok.sum() > 30
        assert np.all(np.abs(found[ok] / truth[ok] - 1) < 0.05)


def test_track_params_are_validated(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("track:\n  lk_window: 20\n")
    with pytest.raises(ParamError, match="track.lk_window"):
        C.load(p)
    p.write_text("track:\n  colour: red\n")
    with pytest.raises(ParamError, match="track.colour"):
        C.load(p)
    p.write_text("track:\n  point: corners\n")
    with pytest.raises(ParamError, match="track.point"):
        C.load(p)


def _run(tracked, mcap, tmp_path):
    import argparse

    from pipeline.perception import track

    args = argparse.Namespace(params=str(tracked[0]["params"]), input=str(mcap), frames=str(tmp_path / "f.parquet"),
                              meta_dir=str(tmp_path / "meta"), metrics=str(tmp_path / "m.json"))
    return track.run(args)


def test_truncated_mcap_is_a_data_error_and_writes_nothing(tracked, tmp_path):
    data = tracked[0]["mcap"].read_bytes()
    bad = tmp_path / "cut.mcap"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataError, match="cut.mcap.*truncated"):
        _run(tracked, bad, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.mcap"]


def _rewrite(src, dst, drop=None, rename_schema=None):
    """Copy an MCAP without one topic, or with one topic's schema renamed."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        w = Writer(g)
        w.start()
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages():
            if channel.topic == drop:
                continue
            if channel.id not in channels:
                name = rename_schema[1] if rename_schema and channel.topic == rename_schema[0] else schema.name
                key = (name, schema.id)
                if key not in schemas:
                    schemas[key] = w.register_schema(name, schema.encoding, schema.data)
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding, schemas[key])
            w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        w.finish()


def test_missing_topic_names_it(tracked, tmp_path):
    bad = tmp_path / "no_touch.mcap"
    _rewrite(tracked[0]["mcap"], bad, drop="/touch")
    with pytest.raises(DataError, match="'/touch' is missing") as e:
        R.check(bad)
    assert e.value.column == "/touch"


def test_wrong_schema_names_the_topic(tracked, tmp_path):
    bad = tmp_path / "schema.mcap"
    _rewrite(tracked[0]["mcap"], bad, rename_schema=("/camera/left/image", "foxglove.RawImage"))
    with pytest.raises(DataError, match="/camera/left/image.*foxglove.RawImage"):
        _run(tracked, bad, tmp_path)
    assert not (tmp_path / "f.parquet").exists() and not (tmp_path / "m.json").exists()


def test_frames_with_a_missing_column_name_it(tracked, tmp_path):
    import pyarrow.parquet as pq

    t = pq.read_table(tracked[0]["frames"]).drop(["u.elbow"])
    bad = tmp_path / "frames.parquet"
    pq.write_table(t, bad)
    with pytest.raises(DataError, match="u.elbow") as e:
        frames_table.read(bad)
    assert e.value.column == "u.elbow"


def test_tracked_point_is_the_visible_hand_centroid(tracked):
    """Replay samples of the short capture in the render model: the tracked position is the
    centroid of the hand link's pixels in the renderer's segmentation, to a pixel."""
    from pipeline.capture.config import from_dict
    from pipeline.capture.record import scene_config
    from pipeline.simulation import cameras
    from pipeline.simulation.scene import View

    df, _ = frames_table.read(tracked[0]["frames"])
    keys = [m["depression_m"] for _, _, m in R._iter(tracked[0]["mcap"], ["/piano/keys"])]
    view = View(scene_config(from_dict({})))
    errs = []
    try:
        for i in range(0, len(df), 4):
            q = np.radians(df.loc[i, [f"q.{j}" for j in JOINTS]].to_numpy(float))
            view.set_state([*q, 0.0, 0.0, 0.0], [-d for d in keys[i]])
            for eye in R.EYES:
                s = R.SIDE[eye]
                _, seg = cameras.render(view.eyes[eye], view.client)
                ys, xs = np.nonzero(cameras.link_mask(seg, view.robot.id, view.robot.hand))
                if len(xs) > 100 and not df.loc[i, f"lost.{s}"]:
                    errs.append(np.hypot(df.loc[i, f"v.x_{s}"] - (xs.mean() + 0.5), df.loc[i, f"v.y_{s}"] - (ys.mean() + 0.5)))
    finally:
        view.close()
    assert len(errs) >= 15
    assert np.median(errs) < 0.5 and np.max(errs) < 1.5


def test_cli_reports_a_bad_recording_without_a_traceback(tracked, tmp_path, capsys):
    from pipeline.cli import main

    bad = tmp_path / "empty.mcap"
    bad.write_bytes(b"")
    rc = main(["track", "--params", str(tracked[0]["params"]), "--input", str(bad),
               "--frames", str(tmp_path / "f.parquet"), "--meta-dir", str(tmp_path / "meta"),
               "--metrics", str(tmp_path / "m.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "empty.mcap" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.mcap"]


def test_the_tracker_is_chosen_by_name_and_an_unknown_one_is_refused(tmp_path):
    from pipeline.perception import trackers
    from pipeline.perception.hand import HandTracker

    assert isinstance(trackers.make(C.TrackConfig()), HandTracker)
    p = tmp_path / "params.yaml"
    p.write_text("track:\n  tracker: sift\n")
    with pytest.raises(ParamError, match=r"track.tracker.*unknown tracker 'sift'.*grey_blob"):
        trackers.check(C.load(p), str(p))


def test_no_ridge_on_collinear_blob_features_is_a_param_error_naming_it(tracked, tmp_path):
    """Degree 2 squares the 0/1 border columns (the same column twice): without a ridge the fit
    has no unique solution; the error names track.centre_ridge and nothing is written."""
    params = tmp_path / "params.yaml"
    params.write_text("track:\n  workers: 1\n  centre_min_frames: 10\n  centre_ridge: 0\n")
    import argparse

    from pipeline.perception import track

    args = argparse.Namespace(params=str(params), input=str(tracked[0]["mcap"]), frames=str(tmp_path / "f.parquet"),
                              meta_dir=str(tmp_path / "meta"), metrics=str(tmp_path / "m.json"))
    with pytest.raises(ParamError, match="track.centre_ridge"):
        track.run(args)
    assert not (tmp_path / "f.parquet").exists() and not (tmp_path / "m.json").exists()
