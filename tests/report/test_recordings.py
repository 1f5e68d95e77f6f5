"""Each .rrd written from small inputs, opened with rerun's own reader (rerun.chunk.RrdReader):
entity paths, row counts, timelines, values and the default blueprint."""

from __future__ import annotations

import numpy as np
import pytest
from rerun.chunk import RrdReader

from pipeline import layout, params as P
from pipeline.cli import main
from pipeline.dataset import tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.errors import DataError
from pipeline.models import load_checkpoint
from pipeline.report import inputs as I, recordings as RC, rrd
from tests.report.conftest import N_ROWS, imitation_tables, prediction_tables, write

CASES = ("complete", "vision_only")


def scalars(path, entity) -> np.ndarray:
    """The Scalars logged at ``entity``, in row order, read with rerun's reader."""
    out = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") == entity and not chunk.is_static:
            col = chunk.to_record_batch().column("Scalars:scalars").to_pylist()
            out += [v[0] for v in col]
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


def test_reconstruction_blueprint_opens_on_the_t_blocks_of_each_case(reconstruction):
    c = rrd.read(reconstruction)
    assert c.blueprints == 1
    origins = {(kind, origin) for kind, _, origin in c.views}
    for case in CASES:
        for b in layout.BLOCKS.values():
            if b.time == "t":
                assert ("TimeSeries", f"reconstruction/{case}/{b.name}") in origins


def test_prediction_recording(tmp_path):
    one, multi = prediction_tables(sources=("self", "piano_human"), n=6, starts=3, horizon=4)
    out = tmp_path / "prediction.rrd"
    rc = main(["record", "prediction", "--params", "params.yaml", "--one-step", write(tmp_path / "one.parquet", one),
               "--multi-step", write(tmp_path / "multi.parquet", multi), "--out", str(out)])
    assert rc == 0
    c = rrd.read(out)
    for src in ("self", "piano_human"):
        for v in I.V:
            for s in RC.SERIES:
                assert c.rows[f"prediction/one_step/{src}/{v}/{s}"] == 6
        for eye in ("L", "R"):
            for s in ("true", "mean", "std"):
                assert c.rows[f"prediction/multi_step/{src}/{eye}/{s}"] == 3  # one rollout per start
            assert c.timelines[f"prediction/multi_step/{src}/{eye}/mean"] == {"start"}
    assert ("2D", "prediction/multi_step/piano_human/R") in {(k, o) for k, _, o in c.views}
    got = scalars(out, "prediction/one_step/self/x_L/upper")
    d = one[one["source"] == "self"].sort_values("sample")
    np.testing.assert_allclose(got, d["mean.x_L"] + d["std.x_L"])


def test_prediction_every_nth_start(tmp_path):
    one, multi = prediction_tables(sources=("self",), starts=5)
    info = RC.write_prediction(tmp_path / "p.rrd", one, multi, every=2)
    assert info["bytes"] > 0
    assert rrd.read(tmp_path / "p.rrd").rows["prediction/multi_step/self/L/true"] == 3  # starts 0, 2, 4


def test_imitation_recording_replays_the_arm(tmp_path):
    traj, notes = imitation_tables(targets=("babbling_0", "piano_human"), steps=4)
    out = tmp_path / "imitation.rrd"
    rc = main(["record", "imitation", "--params", "params.yaml", "--trajectories", write(tmp_path / "t.parquet", traj),
               "--notes", write(tmp_path / "n.parquet", notes), "--out", str(out)])
    assert rc == 0
    c = rrd.read(out)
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


def test_tracking_recording(short_capture, tmp_path):
    out = tmp_path / "tracking.rrd"
    params = tmp_path / "params.yaml"
    params.write_text("cases:\n  complete:\n    present: [q_t]\nreport:\n  reconstruction_cases: [complete]\n  tracking_samples: 5\n")
    rc = main(["record", "tracking", "--params", str(params), "--mcap", str(short_capture["mcap"]),
               "--frames", str(short_capture["frames"]), "--out", str(out)])
    assert rc == 0
    c = rrd.read(out)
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


def test_a_damaged_recording_is_a_data_error(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording")
    with pytest.raises(DataError, match="bad.rrd"):
        rrd.read(bad)
