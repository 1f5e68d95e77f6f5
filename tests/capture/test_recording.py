import json

import cv2
import numpy as np
from mcap.reader import make_reader

from pipeline.capture.config import from_dict
from pipeline.capture.reading import decoders
from pipeline.capture.record import capture_to
from pipeline.layout import JOINTS, URDF_JOINTS
from pipeline.simulation.robot import urdf_arm_limits_deg

from .conftest import SHORT

PER_SAMPLE = ("/joint_states", "/joint_commands", "/camera/left/image", "/camera/right/image",
              "/camera/left/calibration", "/camera/right/calibration", "/touch", "/piano/keys",
              "/ground_truth/hand")


def test_file_is_chunked_indexed_and_complete(short_capture):
    path, _ = short_capture
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=decoders())
        summary = reader.get_summary()
        topics = {ch.topic for ch in summary.channels.values()}
        assert summary.statistics.chunk_count >= 1 and summary.chunk_indexes
        assert set(PER_SAMPLE) | {"/midi", "/tf"} <= topics
        meta = {m.name: m for m in reader.iter_metadata()}
    params = json.loads(meta["babble"].metadata["params"])
    assert params["samples"] == SHORT["samples"] and meta["babble"].metadata["seed"] == str(SHORT["seed"])
    assert "pybullet" in json.loads(meta["babble"].metadata["versions"])


def test_every_per_sample_topic_has_one_message_per_sample_at_the_same_times(messages):
    n = SHORT["samples"]
    times = [t for t, _ in messages["/joint_states"]]
    assert len(times) == n
    assert np.allclose(np.diff(times), 1e9 / 4.0)  # sample_rate 4 Hz on the simulated clock
    for topic in PER_SAMPLE:
        assert [t for t, _ in messages[topic]] == times, topic
    for topic in ("/joint_commands", "/touch", "/ground_truth/hand"):
        assert all(m["timestamp_ns"] == t for t, m in messages[topic])


def test_images_decode_to_240x320x3(messages):
    for topic in ("/camera/left/image", "/camera/right/image"):
        for _, msg in messages[topic][:5]:
            img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
            assert msg.format == "png" and img.shape == (240, 320, 3)


def test_true_hand_pixel_is_inside_the_image_and_on_the_hand_when_in_view(messages):
    seen = 0
    for _, gt in messages["/ground_truth/hand"]:
        for eye in ("left", "right"):
            e = gt[eye]
            if e["in_view"]:
                seen += 1
                assert 0 <= e["u"] < 320 and 0 <= e["v"] < 240 and e["depth_m"] > 0
    assert seen > 0.5 * 2 * len(messages["/ground_truth/hand"])


def test_joint_positions_stay_within_the_babbling_limits(messages):
    limits = from_dict({}).joint_limits
    model = urdf_arm_limits_deg()
    for _, msg in messages["/joint_states"]:
        assert [j.name for j in msg.joints[:4]] == [URDF_JOINTS[j] for j in JOINTS]  # the URDF's names
        for name, j in zip(JOINTS, msg.joints):
            q = np.degrees(j.position)
            lo, hi = limits[name]
            assert lo - 1.0 <= q <= hi + 1.0, (name, q)  # one control period of overshoot at most
            assert model[name][0] <= q <= model[name][1]


def test_clipping_is_recorded(messages):
    for _, cmd in messages["/joint_commands"]:
        u, raw, clipped = map(np.array, (cmd["velocity_deg_s"], cmd["babble_deg_s"], cmd["clipped"]))
        assert np.array_equal(u[~clipped], raw[~clipped])  # values are rounded to 1e-6 in the file
        assert np.all(np.abs(raw) <= 20.0) and np.all(np.abs(u) <= 60.0)  # u_max, speed limit


def test_tight_limits_clip_the_commands_and_hold_the_joints(tmp_path):
    tight = {"shoulder_pitch": [-37.0, -33.0], "shoulder_roll": [33.0, 37.0],
             "shoulder_yaw": [-2.0, 2.0], "elbow": [48.0, 52.0]}
    path = tmp_path / "tight.mcap"
    # random amplitudes (out_and_back aims inside the box and is rarely clipped)
    capture_to(from_dict({"samples": 12, "joint_limits": tight, "pattern": "random", "u_max": 20.0}), path)
    from pipeline.capture.reading import iter_messages

    clipped = sum(sum(m["clipped_controls"]) for _, _, m in iter_messages(path, ["/joint_commands"]))
    assert clipped > 0
    for _, _, msg in iter_messages(path, ["/joint_states"]):
        for name, j in zip(JOINTS, msg.joints):
            lo, hi = tight[name]
            assert lo - 0.5 <= np.degrees(j.position) <= hi + 0.5


def test_notes_sound_only_while_their_key_is_down(messages):
    sounding: set[int] = set()
    events = messages.get("/midi", [])
    keys = messages["/piano/keys"]
    assert events and any(k["sounding"] for _, k in keys)
    for t, ev in events:
        if ev["event"] == "note_on":
            assert ev["note"] not in sounding and 1 <= ev["velocity"] <= 127
            sounding.add(ev["note"])
        else:
            assert ev["note"] in sounding and ev["velocity"] == 0
            sounding.discard(ev["note"])
    for _, k in keys:
        depth = dict(zip(range(len(k["depression_m"])), k["depression_m"]))
        for note in k["sounding"]:
            idx = _key_of(note)
            assert depth[idx] > 0.3 * 0.010  # down past the release point


def test_touch_is_the_thresholded_mean_of_60_taxels(messages):
    touches = 0
    for _, m in messages["/touch"]:
        assert len(m["taxels"]) == 60 and all(0.0 <= a <= 1.0 for a in m["taxels"])
        assert abs(np.mean(m["taxels"]) - m["mean"]) < 1e-5
        assert m["touch"] == (m["mean"] > m["threshold"])
        assert m["touch"] <= (m["force_n"] > 0)
        touches += m["touch"]
    assert 0 < touches < len(messages["/touch"])


def _key_of(note: int) -> int:
    from pipeline.simulation.piano import notes

    return notes().index(note)


def test_same_seed_gives_the_same_bytes(short_capture, tmp_path):
    path, _ = short_capture
    again = tmp_path / "again.mcap"
    capture_to(from_dict(SHORT), again)
    assert again.read_bytes() == path.read_bytes()


def test_render_workers_give_the_same_recording_as_rendering_in_process(short_capture, tmp_path):
    """Each eye in a worker, the samples written one behind the physics: every message the same
    (topic, times, sequence, bytes), in the same order; only the params recorded differ."""
    from mcap.reader import make_reader

    path = tmp_path / "parallel.mcap"
    capture_to(from_dict({**SHORT, "parallel_render": True}), path)

    def read(p):
        with open(p, "rb") as f:
            reader = make_reader(f)
            msgs = [(ch.topic, m.log_time, m.publish_time, m.sequence, m.data)
                    for _, ch, m in reader.iter_messages(log_time_order=False)]
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        return msgs, meta

    (ours, our_meta), (theirs, their_meta) = read(short_capture[0]), read(path)
    assert len(theirs) == len(ours) > 10 * SHORT["samples"]
    assert theirs == ours
    params = json.loads(their_meta["babble"].pop("params"))
    assert params.pop("parallel_render") is True
    assert params == {k: v for k, v in json.loads(our_meta["babble"].pop("params")).items() if k != "parallel_render"}
    assert their_meta == our_meta
