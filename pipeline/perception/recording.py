"""Reading a babbling MCAP for the track stage, checking what it holds.

A truncated file (no summary), a missing topic or a topic with another schema is a
DataError naming the file and the topic, found before any work is done. Images are decoded
lazily, one eye at a time (``iter_images``); every other signal is read at once
(``read_signals``) into arrays over the samples, keyed by log time.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.capture import reading
from pipeline.errors import DataError
from pipeline.layout import EYES, JOINTS, SIDE, URDF_JOINTS  # noqa: F401 (EYES, SIDE: read as R.EYES, R.SIDE)

# topic -> schema name the capture writes (docs/simulation.md)
SCHEMAS = {
    "/joint_states": "foxglove.JointStates",
    "/joint_commands": "icub_mvae.JointCommand",
    "/camera/left/image": "foxglove.CompressedImage",
    "/camera/right/image": "foxglove.CompressedImage",
    "/touch": "icub_mvae.Touch",
    "/piano/keys": "icub_mvae.PianoKeys",
    "/midi": "icub_mvae.MidiEvent",
    "/ground_truth/hand": "icub_mvae.HandGroundTruth",
}
OPTIONAL = {"/midi"}  # a short capture may never sound a note; the keys say what sounds


def image_topic(eye: str) -> str:
    return f"/camera/{eye}/image"


def check(path, topics=None) -> dict:
    """The file's index checked against SCHEMAS: {topic: message count}, metadata by name. A
    file whose summary is lost is read from its complete records (pipeline.capture.reading)."""
    topics = list(SCHEMAS) if topics is None else list(topics)
    idx = reading.index(path)  # missing, a folder, unreadable, not MCAP or damaged: a DataError
    found = idx.topics()
    out = {}
    for topic in topics:
        if topic not in found:
            if topic in OPTIONAL:
                out[topic] = 0
                continue
            raise DataError(path, f"topic '{topic}' is missing", column=topic)
        ch = found[topic]
        name = idx.schema_name(ch) or "(none)"
        if name != SCHEMAS[topic]:
            raise DataError(path, f"topic '{topic}' has schema '{name}', expected '{SCHEMAS[topic]}'", column=topic)
        out[topic] = idx.counts.get(ch.id, 0)
    return {"counts": out, "metadata": idx.metadata}


def _iter(path, topics):
    yield from reading.iter_messages(path, topics)  # a damaged message is a DataError naming it


def iter_images(path, eye: str):
    """(log time ns, BGR image 240 x 320 x 3) of one eye, in time order."""
    topic = image_topic(eye)
    for _, t, msg in _iter(path, [topic]):
        img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise DataError(path, f"topic '{topic}': image at {t} ns does not decode (format {msg.format!r})",
                            column=topic)
        yield t, img


def _field(path, topic, t, msg, key):
    try:
        return msg[key]
    except (KeyError, TypeError):
        raise DataError(path, f"topic '{topic}': message at {t} ns lacks field '{key}'", column=topic) from None


@dataclass
class Signals:
    """Per-sample signals (one row per /joint_states message), physical units."""

    time_ns: np.ndarray  # int64
    q_deg: np.ndarray  # N x 4, layout.JOINTS order
    u_deg_s: np.ndarray  # N x 4
    cycle: np.ndarray  # int
    phase: np.ndarray
    touch_mean: np.ndarray
    note: np.ndarray  # MIDI note sounding (the latest started), -1 silent
    notes_sounding: np.ndarray  # how many notes sound at once
    truth: dict  # eye -> dict(u, v, in_view, hand_pixels) arrays; for scoring only
    dropped: int  # samples without every signal


def _truth_arrays(n: int) -> dict:
    return {e: {"u": np.full(n, np.nan), "v": np.full(n, np.nan), "in_view": np.zeros(n, bool),
                "hand_pixels": np.zeros(n, dtype=np.int64),
                "visible_u": np.full(n, np.nan), "visible_v": np.full(n, np.nan)} for e in EYES}


def _fill_truth(path, truth: dict, i: int, t: int, gt) -> None:
    """Row i of the truth arrays from one /ground_truth/hand message."""
    for e in EYES:
        g = _field(path, "/ground_truth/hand", t, gt, e)
        truth[e]["u"][i] = float(_field(path, "/ground_truth/hand", t, g, "u"))
        truth[e]["v"][i] = float(_field(path, "/ground_truth/hand", t, g, "v"))
        truth[e]["in_view"][i] = bool(_field(path, "/ground_truth/hand", t, g, "in_view"))
        truth[e]["hand_pixels"][i] = int(_field(path, "/ground_truth/hand", t, g, "hand_pixels"))
        for k in ("visible_u", "visible_v"):  # null when no hand pixel is in the image
            value = g.get(k)
            truth[e][k][i] = np.nan if value is None else float(value)


class _Sound:
    """The note sounding at each sample, from /piano/keys with /midi for the order."""

    def __init__(self, path, midi: list):
        self.path = path
        self.midi = sorted(midi)
        self.started: dict[int, int] = {}  # note -> log time of its latest note_on
        self.mi = 0

    def at(self, t: int, keys) -> tuple[int, int]:
        """(the note sounding at t, -1 silent; how many notes sound)."""
        midi = self.midi
        while self.mi < len(midi) and midi[self.mi][0] <= t:
            if midi[self.mi][1] == "note_on":
                self.started[int(midi[self.mi][2])] = midi[self.mi][0]
            self.mi += 1
        sounding = [int(s) for s in _field(self.path, "/piano/keys", t, keys, "sounding")]
        if not sounding:
            return -1, 0
        # several at once: the one struck last, as a MIDI monophonic voice would
        return max(sounding, key=lambda s: (self.started.get(s, -1), s)), len(sounding)


def _midi_event(path, t, msg) -> tuple:
    return (t, _field(path, "/midi", t, msg, "event"), _field(path, "/midi", t, msg, "note"))


def read_signals(path) -> Signals:
    topics = ["/joint_states", "/joint_commands", "/touch", "/piano/keys", "/midi", "/ground_truth/hand"]
    by: dict[str, dict[int, object]] = {t: {} for t in topics}
    midi = []
    for topic, t, msg in _iter(path, topics):
        if topic == "/midi":
            midi.append(_midi_event(path, t, msg))
        else:
            by[topic][t] = msg
    times = sorted(by["/joint_states"])
    keep = [t for t in times if all(t in by[k] for k in topics if k != "/midi")]
    dropped = len(times) - len(keep)
    n = len(keep)
    q = np.full((n, 4), np.nan)
    u = np.full((n, 4), np.nan)
    cycle = np.zeros(n, dtype=np.int64)
    phase = np.zeros(n)
    tmean = np.zeros(n)
    note = np.full(n, -1, dtype=np.int64)
    n_sounding = np.zeros(n, dtype=np.int64)
    truth = _truth_arrays(n)
    sound = _Sound(path, midi)
    for i, t in enumerate(keep):
        js = by["/joint_states"][t]
        names = [j.name for j in js.joints]
        for k, joint in enumerate(JOINTS):
            urdf = URDF_JOINTS[joint]  # /joint_states names the joints as the URDF does
            if urdf not in names:
                raise DataError(path, f"topic '/joint_states': message at {t} ns has no joint '{urdf}'",
                                column="/joint_states")
            q[i, k] = math.degrees(js.joints[names.index(urdf)].position)
        cmd = by["/joint_commands"][t]
        cnames = list(_field(path, "/joint_commands", t, cmd, "names"))
        vel = _field(path, "/joint_commands", t, cmd, "velocity_deg_s")
        for k, joint in enumerate(JOINTS):
            if joint not in cnames:
                raise DataError(path, f"topic '/joint_commands': message at {t} ns has no joint '{joint}'",
                                column="/joint_commands")
            u[i, k] = float(vel[cnames.index(joint)])
        cycle[i] = int(_field(path, "/joint_commands", t, cmd, "cycle"))
        phase[i] = float(_field(path, "/joint_commands", t, cmd, "phase"))
        tmean[i] = float(_field(path, "/touch", t, by["/touch"][t], "mean"))
        note[i], n_sounding[i] = sound.at(t, by["/piano/keys"][t])
        _fill_truth(path, truth, i, t, by["/ground_truth/hand"][t])
    return Signals(np.array(keep, dtype=np.int64), q, u, cycle, phase, tmean, note, n_sounding, truth, dropped)


# --- recordings of other agents (pipeline/capture/observe.py) ---------------------------

OBSERVED_TOPICS = ("/camera/left/image", "/camera/right/image", "/piano/keys", "/midi", "/ground_truth/hand")


@dataclass
class ObservedSignals:
    """Per-sample signals of an observation (one row per /ground_truth/hand message)."""

    time_ns: np.ndarray  # int64
    note: np.ndarray  # MIDI note the demonstrator sounds (the latest struck), -1 silent
    notes_sounding: np.ndarray
    truth: dict  # the OTHER agent's hand; for scoring only
    note_ons: list  # [(time ns, note, velocity)] from /midi
    dropped: int  # samples without every signal


def read_observed_signals(path) -> ObservedSignals:
    topics = ["/piano/keys", "/midi", "/ground_truth/hand"]
    by: dict[str, dict[int, object]] = {t: {} for t in topics}
    midi, note_ons = [], []
    for topic, t, msg in _iter(path, topics):
        if topic == "/midi":
            midi.append(_midi_event(path, t, msg))
            if midi[-1][1] == "note_on":
                note_ons.append((t, int(midi[-1][2]), int(_field(path, topic, t, msg, "velocity"))))
        else:
            by[topic][t] = msg
    times = sorted(by["/ground_truth/hand"])
    keep = [t for t in times if t in by["/piano/keys"]]
    n = len(keep)
    note = np.full(n, -1, dtype=np.int64)
    n_sounding = np.zeros(n, dtype=np.int64)
    truth = _truth_arrays(n)
    sound = _Sound(path, midi)
    for i, t in enumerate(keep):
        note[i], n_sounding[i] = sound.at(t, by["/piano/keys"][t])
        _fill_truth(path, truth, i, t, by["/ground_truth/hand"][t])
    return ObservedSignals(np.array(keep, dtype=np.int64), note, n_sounding, truth, note_ons, len(times) - n)


def observe_info(metadata: dict) -> dict | None:
    """From an observation's `observe` metadata record: agent, seed, sample rate, keyboard
    notes, the notes asked; None for a file without one (a babbling recording)."""
    if "observe" not in metadata:
        return None
    rec = metadata["observe"]
    try:
        scene = json.loads(rec.get("scene", "{}"))
        keyboard = json.loads(rec.get("keyboard", "{}"))
        demo = json.loads(rec.get("demonstration", "{}"))
    except json.JSONDecodeError:
        scene, keyboard, demo = {}, {}, {}
    seed = rec.get("seed")
    return {"agent": rec.get("agent"), "seed": int(seed) if seed is not None and seed.isdigit() else seed,
            "sample_rate": scene.get("sample_rate"), "notes": keyboard.get("notes"),
            "notes_asked": demo.get("notes_asked", [])}


def babble_info(metadata: dict) -> dict:
    """sample_rate and keyboard notes from the capture's `babble` metadata record."""
    rec = metadata.get("babble", {})
    try:
        params = json.loads(rec.get("params", "{}"))
        keyboard = json.loads(rec.get("keyboard", "{}"))
    except json.JSONDecodeError:
        params, keyboard = {}, {}
    return {"sample_rate": params.get("sample_rate"), "notes": keyboard.get("notes"),
            "seed": params.get("seed"), "samples": params.get("samples")}
