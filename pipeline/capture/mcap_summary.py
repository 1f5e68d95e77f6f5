"""`python -m pipeline summary FILE`: topics, schemas, counts, duration and image size."""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from pipeline.capture import reading


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="an MCAP recording")


def summarize(path) -> str:
    idx = reading.index(path)  # missing, a folder, unreadable, not MCAP or damaged: a DataError
    duration = (idx.end_ns - idx.start_ns) / 1e9 if idx.message_count else 0.0
    lines = [f"{path}"]
    if idx.recovered:
        lost = f"{idx.lost} messages lost" if idx.lost is not None else f"at least {idx.lost_at_least} messages lost"
        lines.append(f"  RECOVERED without its summary ({idx.stopped}): {lost}")
    lines.append(f"  messages: {idx.message_count}  chunks: {idx.chunk_count if not idx.recovered else '-'}  "
                 f"duration: {duration:.3f} s ({(idx.start_ns or 0) / 1e9:.3f} to {(idx.end_ns or 0) / 1e9:.3f})")
    lines.append(f"  {'topic':28s} {'schema':32s} {'encoding':9s} {'messages':>8s}")
    image_topics = []
    for cid, ch in sorted(idx.channels.items(), key=lambda kv: kv[1].topic):
        name = idx.schema_name(ch) or "-"
        if name == "foxglove.CompressedImage" and ch.message_encoding == "protobuf":
            image_topics.append(ch.topic)
        lines.append(f"  {ch.topic:28s} {name:32s} {ch.message_encoding:9s} {idx.counts.get(cid, 0):8d}")
    for topic in image_topics:
        for _, _, msg in reading.iter_messages(path, [topic]):
            img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
            shape = "undecodable" if img is None else f"{img.shape[1]}x{img.shape[0]}x{img.shape[2]}"
            lines.append(f"  image {topic}: {shape} {msg.format}")
            break
    for name in sorted(idx.metadata):
        lines.append(f"  metadata: {name}")
    for name, media_type, size in sorted(idx.attachments):
        lines.append(f"  attachment: {name} ({media_type}, {size} bytes)")
    return "\n".join(lines)


def run(args) -> int:
    print(summarize(args.file))
    return 0
