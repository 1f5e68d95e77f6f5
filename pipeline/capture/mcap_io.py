"""MCAP recording: Foxglove protobuf schemas where one exists, JSON schemas for the rest.

Every message's log time (and publish time) is simulated time in nanoseconds from the start
of the capture, so that a seed gives the same bytes. The file is written to a temporary path
beside the final one and renamed only when complete.
"""

from __future__ import annotations

import json

from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import register_schema

from pipeline.simulation.piano import NUM_KEYS
from pipeline.simulation.touch import NUM_TAXELS

LIBRARY = "icub-mvae-pipeline capture"

PROTO_TOPICS = {
    "/joint_states": JointStates,
    "/camera/left/image": CompressedImage,
    "/camera/right/image": CompressedImage,
    "/camera/left/calibration": CameraCalibration,
    "/camera/right/calibration": CameraCalibration,
    "/tf": FrameTransforms,  # every frame at every sample (the robot's links, the eyes)
}

_num = {"type": "number"}
_eye_gt = {
    "type": "object",
    "properties": {
        "u": {**_num, "description": "exact pixel column of the hand centre (0 = left edge)"},
        "v": {**_num, "description": "exact pixel row (0 = top edge)"},
        "depth_m": {**_num, "description": "distance along the optical axis"},
        "in_view": {"type": "boolean", "description": "in front of the eye and inside the image"},
        "hand_pixels": {"type": "integer", "description": "hand pixels drawn in this image (0 if hidden)"},
        "visible_u": {"type": ["number", "null"],
                      "description": "column of the centroid of the hand's visible pixels (null if none)"},
        "visible_v": {"type": ["number", "null"], "description": "row of that centroid (null if none)"},
    },
}
_floats = lambda n, what: {"type": "array", "items": _num, "minItems": n, "maxItems": n, "description": what}

JSON_SCHEMAS = {
    "/joint_commands": ("icub_mvae.JointCommand", {
        "type": "object",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "names": {"type": "array", "items": {"type": "string"}},
            "velocity_deg_s": _floats(4, "command sent to the joints (after clipping), deg/s"),
            "babble_deg_s": _floats(4, "babbling command before clipping, deg/s"),
            "clipped": {"type": "array", "items": {"type": "boolean"},
                        "description": "this command was clipped to keep the joint in its range"},
            "clipped_controls": {"type": "array", "items": {"type": "integer"},
                                 "description": "control updates clipped since the previous sample"},
            "cycle": {"type": "integer"},
            "phase": {**_num, "description": "position in the cycle, 0-1"},
        },
    }),
    "/touch": ("icub_mvae.Touch", {
        "type": "object",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "taxels": _floats(NUM_TAXELS, "activation of each hand taxel, 0-1"),
            "mean": {**_num, "description": "mean taxel activation"},
            "threshold": _num,
            "touch": {"type": "boolean", "description": "mean > threshold"},
            "force_n": {**_num, "description": "total normal contact force on the hand"},
            "contacts": {"type": "integer"},
        },
    }),
    "/midi": ("icub_mvae.MidiEvent", {
        "type": "object",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "event": {"type": "string", "enum": ["note_on", "note_off"]},
            "note": {"type": "integer", "description": "MIDI note number"},
            "velocity": {"type": "integer", "description": "1-127 for note_on, 0 for note_off"},
            "key": {"type": "integer", "description": "key index, 0 = the robot's leftmost"},
            "channel": {"type": "integer"},
        },
    }),
    "/piano/keys": ("icub_mvae.PianoKeys", {
        "type": "object",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "depression_m": _floats(NUM_KEYS, "how far each key is down"),
            "sounding": {"type": "array", "items": {"type": "integer"},
                         "description": "MIDI notes sounding at this instant"},
        },
    }),
    "/ground_truth/hand": ("icub_mvae.HandGroundTruth", {
        "type": "object",
        "description": "for scoring the tracker only",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "frame_id": {"type": "string"},
            "position_m": _floats(3, "hand centre in the world frame"),
            "left": _eye_gt,
            "right": _eye_gt,
        },
    }),
}


def _stamp(msg_timestamp, t_ns: int) -> None:
    msg_timestamp.seconds, msg_timestamp.nanos = divmod(t_ns, 1_000_000_000)


class Recording:
    """An MCAP file being written: register once, then ``proto`` / ``json`` per message."""

    def __init__(self, stream, chunk_size: int = 1024 * 1024, topics=None):
        """``topics``: the topics to register (default: every one, the babbling file's);
        writing to another is a KeyError. Each keeps the schema it has in the babbling file."""
        if topics is not None:
            unknown = sorted(set(topics) - set(PROTO_TOPICS) - set(JSON_SCHEMAS))
            if unknown:
                raise ValueError(f"unknown topics {unknown}")
        wanted = lambda topic: topics is None or topic in topics
        self._writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=LIBRARY)
        self._channels: dict[str, int] = {}
        for topic, cls in PROTO_TOPICS.items():
            if not wanted(topic):
                continue
            schema = register_schema(self._writer, cls)
            self._channels[topic] = self._writer.register_channel(topic, "protobuf", schema)
        for topic, (name, schema) in JSON_SCHEMAS.items():
            if not wanted(topic):
                continue
            sid = self._writer.register_schema(name, "jsonschema",
                                               json.dumps(schema, sort_keys=True).encode())
            self._channels[topic] = self._writer.register_channel(topic, "json", sid)
        self._seq: dict[str, int] = {t: 0 for t in self._channels}

    def _add(self, topic: str, data: bytes, t_ns: int) -> None:
        self._seq[topic] += 1
        self._writer.add_message(self._channels[topic], log_time=t_ns, data=data, publish_time=t_ns,
                                 sequence=self._seq[topic])

    def proto(self, topic: str, msg, t_ns: int) -> None:
        self._add(topic, msg.SerializeToString(deterministic=True), t_ns)

    def json(self, topic: str, obj: dict, t_ns: int) -> None:
        self._add(topic, json.dumps({"timestamp_ns": t_ns, **obj}, sort_keys=True).encode(), t_ns)

    def metadata(self, name: str, data: dict) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})

    def attachment(self, name: str, media_type: str, data: bytes) -> None:
        """A file stored in the recording (times 0: the bytes depend on the content only)."""
        self._writer.add_attachment(create_time=0, log_time=0, name=name, media_type=media_type, data=data)

    def finish(self) -> None:
        self._writer.finish()


def joint_states(t_ns: int, names, q_rad, v_rad_s, effort, held=None) -> JointStates:
    """The measured joints (position, velocity, effort), then ``held``: (name, position) of
    joints that do not move, whose velocity and effort are left unset."""
    msg = JointStates()
    _stamp(msg.timestamp, t_ns)
    for n, q, v, e in zip(names, q_rad, v_rad_s, effort):
        msg.joints.add(name=n, position=float(q), velocity=float(v), effort=float(e))
    for n, q in held or ():
        msg.joints.add(name=n, position=float(q))
    return msg


def compressed_image(t_ns: int, frame_id: str, data: bytes, fmt: str) -> CompressedImage:
    msg = CompressedImage(frame_id=frame_id, data=data, format=fmt)
    _stamp(msg.timestamp, t_ns)
    return msg


def camera_calibration(t_ns: int, frame_id: str, calib: dict) -> CameraCalibration:
    msg = CameraCalibration(frame_id=frame_id, width=calib["width"], height=calib["height"],
                            distortion_model=calib["distortion_model"])
    msg.D.extend(calib["D"])
    msg.K.extend(calib["K"])
    msg.R.extend(calib["R"])
    msg.P.extend(calib["P"])
    _stamp(msg.timestamp, t_ns)
    return msg


def _fill_transform(msg, t_ns: int, position, quat_xyzw) -> None:
    _stamp(msg.timestamp, t_ns)
    msg.translation.x, msg.translation.y, msg.translation.z = (float(v) for v in position)
    (msg.rotation.x, msg.rotation.y, msg.rotation.z, msg.rotation.w) = (float(v) for v in quat_xyzw)


def frame_transforms(t_ns: int, transforms) -> FrameTransforms:
    """One message of transforms: ``transforms`` = (parent, child, position, quaternion xyzw)."""
    msg = FrameTransforms()
    for parent, child, position, quat in transforms:
        _fill_transform(msg.transforms.add(parent_frame_id=parent, child_frame_id=child), t_ns, position, quat)
    return msg
