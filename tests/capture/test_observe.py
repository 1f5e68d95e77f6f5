"""The observe stage on short real demonstrations: what is recorded, the robot out of view,
the notes played, determinism, bad params."""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

from pipeline.capture import mcap_io, observe as ob
from pipeline.capture.config import from_dict as babble_from_dict
from pipeline.capture.reading import decoders, iter_messages
from pipeline.cli import main
from pipeline.errors import DataError, ParamError
from pipeline.capture import agents
from pipeline.simulation import human_body as body, piano
from pipeline.capture.agents import piano_human as ph
from pipeline.simulation.observer import ObserverView
from pipeline.simulation.scene import SceneConfig

SHORT = """
babble: {{}}  # the scene: the babbling's defaults
observe:
  seed: {seed}
  agents: [piano_human, free_motion]
  piano_human:
    melody: [64, 62, 67]  # keys 2, 1, 4: their press points (REFERENCE) are on the keys; key 0's is beside the keyboard, where a press does not reach the note-on depth
    note_period: 3.2
    move_time: 1.0
    press_time: 0.5
    hold: 0.8
    lead_in: 1.0
    lead_out: 1.0
  free_motion:
    duration: 6.0
"""
MELODY = [64, 62, 67]
PER_SAMPLE = ("/camera/left/image", "/camera/right/image", "/camera/left/calibration",
              "/camera/right/calibration", "/piano/keys", "/ground_truth/hand")


# Where a robot's hand centre is at the bottom of its presses of keys 0-4 (world, m): a
# babbling reference for the piano player (the workspace babbling's medians, rounded).
# (the old keyboard's points moved with the keyboard to its place in the babbling's defaults)
REFERENCE = {0: (-0.318, 0.170, 0.045), 1: (-0.342, 0.228, 0.057),
             2: (-0.345, 0.260, 0.058), 3: (-0.346, 0.276, 0.059), 4: (-0.350, 0.303, 0.060)}


def write_reference(path, points=REFERENCE, per_key=6):
    """A babbling-like recording (/piano/keys, /ground_truth/hand at 4 Hz): per key, samples
    with that key at its bottom stop and the hand near the point, between samples at rest."""
    rng = np.random.default_rng(0)
    with open(path, "wb") as f:
        rec = mcap_io.Recording(f, topics=["/piano/keys", "/ground_truth/hand"])
        k = 0
        for key, point in points.items():
            for i in range(2 * per_key):
                down = i % 2 == 0
                dep = [0.0] * piano.NUM_KEYS
                if down:
                    dep[key] = piano.TRAVEL * rng.uniform(0.92, 1.0)
                pos = np.asarray(point) + (rng.normal(0, 0.003, 3) if down else [0.05, 0.0, 0.1])
                t = k * 250_000_000
                rec.json("/piano/keys", {"depression_m": dep, "sounding": []}, t)
                rec.json("/ground_truth/hand", {"frame_id": "world", "position_m": [float(v) for v in pos]}, t)
                k += 1
        rec.finish()
    return path


def write_params(path, seed=0, extra=""):
    path.write_text(SHORT.format(seed=seed) + extra)
    return path


def reference_points(keys=range(5)):
    return {k: np.asarray(REFERENCE[k]) for k in keys}


@pytest.fixture(scope="module")
def observed(tmp_path_factory):
    """The stage, run from the CLI on short demonstrations: {agent: path}."""
    d = tmp_path_factory.mktemp("observe")
    params = write_params(d / "params.yaml")
    ref = write_reference(d / "babbling.mcap")
    assert main(["observe", "--params", str(params), "--out-dir", str(d / "others"), "--babbling", str(ref)]) == 0
    return {a: d / "others" / f"{a}.mcap" for a in ob.AGENTS} | {"params": params, "dir": d, "babbling": ref}


def messages(path) -> dict:
    out: dict[str, list] = {}
    for topic, t, msg in iter_messages(path):
        out.setdefault(topic, []).append((t, msg))
    return out


def summary(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=decoders())
        s = reader.get_summary()
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return s, meta


@pytest.mark.parametrize("agent", ob.AGENTS)
def test_topics_and_schemas_are_the_babbling_files_and_no_robot_state(observed, agent):
    s, meta = summary(observed[agent])
    topics = {c.topic: s.schemas[c.schema_id].name for c in s.channels.values()}
    assert set(topics) == set(ob.TOPICS)
    babbling = {t: c.DESCRIPTOR.full_name for t, c in mcap_io.PROTO_TOPICS.items()}
    babbling |= {t: name for t, (name, _) in mcap_io.JSON_SCHEMAS.items()}
    assert all(topics[t] == babbling[t] for t in topics)
    assert not {"/joint_states", "/joint_commands", "/touch"} & set(topics)
    m = meta["observe"]
    assert m["agent"] == agent and m["seed"] == "0" and "pybullet" in json.loads(m["versions"])
    assert json.loads(m["params"])["piano_human"]["melody"] == MELODY
    assert json.loads(m["scene"]) == {k: babble_from_dict({}).to_dict()[k] for k in ob.SCENE_KEYS}
    assert json.loads(m["scene"])["sample_rate"] == 4.0 and "babble" not in meta


@pytest.mark.parametrize("agent", ob.AGENTS)
def test_every_sample_has_both_images_truth_and_keys_at_4hz(observed, agent):
    msgs = messages(observed[agent])
    times = [t for t, _ in msgs["/ground_truth/hand"]]
    assert np.allclose(np.diff(times), 1e9 / 4.0) and times[0] == 0
    for topic in PER_SAMPLE:
        assert [t for t, _ in msgs[topic]] == times, topic
    for topic in ("/camera/left/image", "/camera/right/image"):
        for _, msg in msgs[topic][::10]:
            img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
            assert msg.format == "png" and img.shape == (240, 320, 3)


@pytest.mark.parametrize("agent", ob.AGENTS)
def test_the_other_hand_is_in_both_views_most_of_the_time(observed, agent):
    gts = [m for _, m in messages(observed[agent])["/ground_truth/hand"]]
    both = [g["left"]["in_view"] and g["right"]["in_view"] and g["left"]["hand_pixels"] > 500
            and g["right"]["hand_pixels"] > 500 for g in gts]
    assert np.mean(both) > 0.8
    for g in gts:
        for e in ("left", "right"):
            if g[e]["in_view"]:
                assert 0 <= g[e]["u"] < 320 and 0 <= g[e]["v"] < 240 and g[e]["depth_m"] > 0


def test_the_robots_own_arm_is_out_of_both_views():
    for agent in ob.AGENTS:
        view = ObserverView(SceneConfig(), agents.get(agent).figure(getattr(ob.ObserveConfig(), agent)))
        try:
            assert view.robot_hand_in_view() == {"left": False, "right": False}
            hand = view.robot_hand_position()
            for eye in view.eyes.values():  # well out: below the image
                assert eye.project(hand)[1] > 240 + 50
            # no pixel of any robot link in either image (segmentation)
            assert view.robot_pixels("left") == 0 and view.robot_pixels("right") == 0
        finally:
            view.close()


def test_piano_human_plays_the_notes_asked_on_midi(observed):
    msgs = messages(observed["piano_human"])
    ons = [m for _, m in msgs["/midi"] if m["event"] == "note_on"]
    offs = [m for _, m in msgs["/midi"] if m["event"] == "note_off"]
    assert [m["note"] for m in ons] == MELODY and len(offs) == len(ons)
    assert all(1 <= m["velocity"] <= 127 for m in ons)
    asked = json.loads(summary(observed["piano_human"])[1]["observe"]["demonstration"])["notes_asked"]
    assert [a["note"] for a in asked] == MELODY
    for a, on in zip(asked, ons):  # each note sounds during its own press
        assert a["time"] < on["timestamp_ns"] / 1e9 < a["time"] + 1.5
    # the keys say the same: a sounding note at some sample for each played note
    sounding = {n for _, m in msgs["/piano/keys"] for n in m["sounding"]}
    assert sounding == set(MELODY)


def test_free_motion_sounds_nothing_and_moves_smoothly(observed):
    msgs = messages(observed["free_motion"])
    assert not msgs.get("/midi")
    pos = np.array([m["position_m"] for _, m in msgs["/ground_truth/hand"]])
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) * 4.0
    assert speed.max() < 0.5 and speed.mean() > 0.01  # m/s: moving, at a human pace


def test_free_motion_stays_in_the_robots_babbled_workspace(observed):
    """The free hand's centre moves among the babbling's hand positions (the reference's), never
    far from every one of them."""
    babbled = np.array([m["position_m"] for _, _, m in iter_messages(observed["babbling"], ["/ground_truth/hand"])])
    pos = np.array([m["position_m"] for _, m in messages(observed["free_motion"])["/ground_truth/hand"]])
    dist = np.min(np.linalg.norm(pos[:, None] - babbled[None], axis=2), axis=1)
    cfg, _ = ob.load(observed["params"])
    assert cfg.free_motion.path == "workspace"
    assert np.median(dist) < 0.02 and dist.max() < 0.06  # the reference's two clusters are 11 cm apart
    with open(observed["free_motion"], "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}["observe"]
    ws = json.loads(meta["demonstration"])["workspace"]
    assert ws["babbled_positions"] == len(babbled) and ws["distance_to_babbled_m"]["max"] == pytest.approx(
        dist.max(), abs=2e-3)


def test_same_seed_same_bytes_other_seed_other_path(observed, tmp_path):
    cfg, babble = ob.load(observed["params"])
    reference = ob.load_reference(cfg, babble, observed["babbling"])
    for agent in ob.AGENTS:  # in this process, as the stage did in its own
        stats = ob.capture_to(agent, cfg, babble, tmp_path / f"{agent}.mcap", reference=reference)
        assert (tmp_path / f"{agent}.mcap").read_bytes() == observed[agent].read_bytes(), agent
        assert stats.robot_pixels == 0  # no robot pixel in any image
        if agent == "piano_human":
            assert stats.notes_asked == MELODY and stats.notes_played == MELODY
    cfg, babble = ob.load(write_params(tmp_path / "p1.yaml", seed=1))
    ob.capture_to("free_motion", cfg, babble, tmp_path / "seed1.mcap",
                  reference=ob.load_reference(cfg, babble, observed["babbling"]))
    assert (tmp_path / "seed1.mcap").read_bytes() != observed["free_motion"].read_bytes()


def test_the_glove_is_the_human_arms_hand():
    arm, glove = body.hand_geometry(body.HUMAN_ARM_URDF), body.hand_geometry(body.GLOVE_URDF)
    assert len(arm["boxes"]) == len(glove["boxes"]) == 4  # palm, fingers, their curled tips, thumb
    for (c1, s1), (c2, s2) in zip(arm["boxes"], glove["boxes"]):
        assert np.array_equal(c1, c2) and np.array_equal(s1, s2)
    # the glove is the robot hand's grey; nothing else of the person is grey
    for urdf in (body.HUMAN_ARM_URDF, body.GLOVE_URDF):
        for mat in ET.parse(urdf).getroot().findall("material"):
            rgb = [float(v) for v in mat.find("color").get("rgba").split()[:3]]
            grey = max(rgb) - min(rgb) < 0.05
            assert grey == (mat.get("name") == body.GLOVE_MATERIAL), mat.get("name")


def test_the_arm_has_adult_lengths_and_its_own_joints():
    root = ET.parse(body.HUMAN_ARM_URDF).getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    assert tuple(n for n, j in joints.items() if j.get("type") == "revolute") == body.HUMAN_JOINTS
    z = lambda name: float(joints[name].find("origin").get("xyz").split()[2])
    assert z("elbow") == -0.30 and z("wrist_flexion") == -0.26  # upper arm, forearm (m)
    # wrist to the middle fingertip along the curled finger: palm, proximal segment, curled tip
    palm, fingers, tips, _ = body.hand_geometry()["boxes"]
    assert 0.16 < palm[1][2] + fingers[1][2] + tips[1][0] < 0.21


def test_the_plan_presses_each_asked_key_once_with_the_hand_where_the_robots_was():
    cfg = ph.PianoHumanConfig(melody=(60, 64, 67), jitter=0.0)
    kp = (-0.33, 0.32, 0.026)  # the babbling's default keyboard
    path, asked = ph.piano_plan(cfg, kp, np.random.default_rng(0), reference_points())
    assert [a[1] for a in asked] == [60, 64, 67] and [a[2] for a in asked] == [0, 2, 4]
    top = kp[2] + body.hand_geometry()["fingertip"][1]
    for t, note, key, pose in asked:
        down = path.at(t + cfg.press_time + cfg.hold / 2)
        assert down[2] == pytest.approx(top - cfg.press_depth)
        # the fingertip on its key, clear of the neighbours
        assert abs(down[1] - body.key_top(key, kp)[1]) <= piano.KEY_PITCH / 2 - 0.007 - ph.SIDE_CLEARANCE + 1e-9
        assert path.at(t)[2] > top + cfg.hover_height - 1e-9
        target = np.asarray(REFERENCE[key]) + np.asarray(cfg.reference_offset)
        assert np.allclose(pose["target"], target)
        assert pose["error_m"] == pytest.approx(np.linalg.norm(pose["centre"] - target))
        if key != 0:  # E, G: the hand centre lands on the robot's (C: its hand beside the keyboard, the nearest reachable)
            assert pose["error_m"] < 0.005
        assert pose["error_m"] < 0.03
        # the pose's hand centre is the glove's centre with the fingertip at the key's bottom stop
        rot = body.playing_rotation(pose["pitch_deg"], pose["yaw_deg"])
        tip_link, radius = body.hand_geometry()["fingertip"]
        centre = pose["fingertip"] + rot @ (body.hand_centre() - tip_link)
        assert np.allclose(centre, pose["centre"]) and pose["fingertip"][2] == pytest.approx(kp[2] - piano.TRAVEL + radius)
    assert path.duration == pytest.approx(cfg.duration())
    with pytest.raises(ValueError):
        ph.piano_plan(ph.PianoHumanConfig(melody=(72,)), kp, np.random.default_rng(0), reference_points())


def test_press_points_are_the_robots_press_bottoms(tmp_path):
    ref = ph.robot_press_points(write_reference(tmp_path / "b.mcap"), 0.9)
    assert set(ref) == set(REFERENCE)
    for k, r in ref.items():
        assert r["samples"] == 6 and np.linalg.norm(r["point"] - REFERENCE[k]) < 0.004
    assert ph.robot_press_points(tmp_path / "b.mcap", 1.0) == {}  # no press reaches the whole travel here
    cfg = ob.from_params({"observe": {"piano_human": {"melody": [60, 72]}}})
    with pytest.raises(DataError) as err:
        ph.press_points_for(cfg.piano_human, ref, tmp_path / "b.mcap")
    assert "melody[1]" in str(err.value) and "key 7" in str(err.value)
    with pytest.raises(DataError):
        ph.robot_press_points(tmp_path / "none.mcap", 0.9)
    (tmp_path / "bad.mcap").write_bytes(b"not an mcap")
    with pytest.raises(DataError):
        ph.robot_press_points(tmp_path / "bad.mcap", 0.9)


def test_the_hand_centre_lands_on_the_press_points(observed):
    """In the recording: at the bottom of each press, the demonstrator's hand centre is where
    the plan put it (physics, IK and motors reach the planned pose)."""
    msgs = messages(observed["piano_human"])
    pos = np.array([m["position_m"] for _, m in msgs["/ground_truth/hand"]])
    dep = np.array([m["depression_m"] for _, m in msgs["/piano/keys"]])
    asked = json.loads(summary(observed["piano_human"])[1]["observe"]["demonstration"])["notes_asked"]
    for a in asked:
        bottom = dep[:, a["key"]] >= 0.6 * piano.TRAVEL
        assert bottom.any()
        assert np.linalg.norm(np.median(pos[bottom], axis=0) - a["hand_centre_planned_m"]) < 0.006, a


@pytest.mark.parametrize("extra, key", [
    ("  bogus: 1\n", "observe.bogus"),
    ("", None),
])
def test_unknown_key_and_defaults(tmp_path, extra, key):
    path = tmp_path / "p.yaml"
    path.write_text(SHORT.format(seed=0) + extra)
    if key is None:
        cfg, babble = ob.load(path)
        assert cfg.piano_human.melody == tuple(MELODY) and babble == babble_from_dict({})
    else:
        with pytest.raises(ParamError) as err:
            ob.load(path)
        assert err.value.key == key


@pytest.mark.parametrize("section, key", [
    ({"piano_human": {"melody": [64, 61]}}, "observe.piano_human.melody[1]"),
    ({"piano_human": {"melody": []}}, "observe.piano_human.melody"),
    ({"piano_human": {"note_period": 2.0}}, "observe.piano_human.note_period"),
    ({"piano_human": {"press_depth": 0.004}}, "observe.piano_human.press_depth"),
    ({"piano_human": {"hold": "long"}}, "observe.piano_human.hold"),
    ({"piano_human": {"shoulder_position": [-1.5, 0.2, 0.4]}}, "observe.piano_human.shoulder_position"),
    ({"piano_human": {"rest_position": [0.1, 0.2]}}, "observe.piano_human.rest_position"),
    ({"piano_human": {"yaw_range_deg": [20, -20]}}, "observe.piano_human.yaw_range_deg"),
    ({"piano_human": {"pitch_range_deg": [0]}}, "observe.piano_human.pitch_range_deg"),
    ({"piano_human": {"reference_press": 0.3}}, "observe.piano_human.reference_press"),
    ({"piano_human": {"reference_offset": [0, 0, 0.2]}}, "observe.piano_human.reference_offset"),
    ({"piano_human": {"key_margin": -0.01}}, "observe.piano_human.key_margin"),
    ({"free_motion": {"max_frequency": 3.0}}, "observe.free_motion.max_frequency"),
    ({"free_motion": {"duration": 0}}, "observe.free_motion.duration"),
    ({"free_motion": {"speed": 1}}, "observe.free_motion.speed"),
    ({"free_motion": {"path": "random"}}, "observe.free_motion.path"),
    ({"free_motion": {"reach_distance": [0.2, 0.1]}}, "observe.free_motion.reach_distance"),
    ({"free_motion": {"reach_speed": 0}}, "observe.free_motion.reach_speed"),
    ({"free_motion": {"pause": [-1, 1]}}, "observe.free_motion.pause"),
    ({"free_motion": {"workspace_tolerance": 0}}, "observe.free_motion.workspace_tolerance"),
    ({"agents": ["robot"]}, "observe.agents[0]"),
    ({"seed": -1}, "observe.seed"),
])
def test_bad_params_name_the_key(section, key):
    with pytest.raises(ParamError) as err:
        cfg = ob.from_params({"observe": section})
        ph.check_reach(cfg.piano_human, babble_from_dict({}).keyboard_position, reference_points())
    assert err.value.key == key


def test_stage_reports_bad_params_without_a_traceback(tmp_path, capsys):
    params = write_params(tmp_path / "p.yaml", extra="  free_motion_typo: {}\n")
    assert main(["observe", "--params", str(params), "--out-dir", str(tmp_path / "o")]) == 2
    assert "observe.free_motion_typo" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_stage_without_the_babbling_reference_names_it(tmp_path, capsys):
    params = write_params(tmp_path / "p.yaml")
    missing = tmp_path / "no_babbling.mcap"
    assert main(["observe", "--params", str(params), "--out-dir", str(tmp_path / "o"), "--babbling", str(missing)]) == 2
    assert "no_babbling.mcap" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    # a reference without the melody's keys: the key is named
    ref = write_reference(tmp_path / "b.mcap", points={2: REFERENCE[2]})
    assert main(["observe", "--params", str(params), "--out-dir", str(tmp_path / "o"), "--babbling", str(ref)]) == 2
    assert "never pressed key 1" in capsys.readouterr().err
    # free_motion alone on its workspace path needs the babbling's hand positions: named
    free = write_params(tmp_path / "f.yaml", extra="").read_text().replace("[piano_human, free_motion]", "[free_motion]")
    (tmp_path / "f.yaml").write_text(free.replace("duration: 6.0", "duration: 0.5"))
    assert main(["observe", "--params", str(tmp_path / "f.yaml"), "--out-dir", str(tmp_path / "o"),
                 "--babbling", str(missing)]) == 2
    assert "no_babbling.mcap" in capsys.readouterr().err
    # ... on the sines path it needs no reference
    (tmp_path / "f.yaml").write_text(free.replace("duration: 6.0", "duration: 0.5\n    path: sines"))
    assert main(["observe", "--params", str(tmp_path / "f.yaml"), "--out-dir", str(tmp_path / "o"),
                 "--babbling", str(missing)]) == 0
    assert (tmp_path / "o" / "free_motion.mcap").exists()


def test_babbling_recording_registers_every_topic(tmp_path):
    """The refactored Recording still registers the babbling file's topics, in order."""
    import io

    buf = io.BytesIO()
    rec = mcap_io.Recording(buf)
    rec.finish()
    sub = io.BytesIO()
    mcap_io.Recording(sub, topics=ob.TOPICS).finish()
    with pytest.raises(ValueError):
        mcap_io.Recording(io.BytesIO(), topics=["/nope"])
    for data, expected in ((buf, list(mcap_io.PROTO_TOPICS) + list(mcap_io.JSON_SCHEMAS)),
                           (sub, [t for t in list(mcap_io.PROTO_TOPICS) + list(mcap_io.JSON_SCHEMAS)
                                  if t in ob.TOPICS])):
        data.seek(0)
        s = make_reader(data).get_summary()
        assert [c.topic for _, c in sorted(s.channels.items())] == expected


def test_samples_cover_the_demonstration():
    cfg = ob.from_params({"observe": {}})
    babble = babble_from_dict({})
    assert ob.samples_of("piano_human", cfg, babble) == int(cfg.piano_human.duration() * 4) + 1
    assert ob.samples_of("free_motion", cfg, babble) == 361
    assert 60 <= cfg.piano_human.duration() <= 120 and 6 <= len(cfg.piano_human.melody) <= 14
    assert len(set(cfg.piano_human.melody)) >= 2 and set(cfg.piano_human.melody) <= set(piano.notes())  # the paper: two keys
    assert dataclasses.asdict(cfg)["agents"] == ob.AGENTS
