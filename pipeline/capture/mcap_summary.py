"""`python -m pipeline summary FILE`: topics, schemas, counts, duration and image size."""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from pipeline.errors import DataError
from pipeline.io import check_input


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="an MCAP recording")


def summarize(path) -> str:
    path = check_input(path, "MCAP recording")  # missing, a folder or unreadable: a DataError
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise DataError(path, "no summary section (not a complete, indexed MCAP file)")
            stats = summary.statistics
            lines = [f"{path}", f"  messages: {stats.message_count}  chunks: {stats.chunk_count}  "
                     f"duration: {(stats.message_end_time - stats.message_start_time) / 1e9:.3f} s "
                     f"({stats.message_start_time / 1e9:.3f} to {stats.message_end_time / 1e9:.3f})"]
            lines.append(f"  {'topic':28s} {'schema':32s} {'encoding':9s} {'messages':>8s}")
            image_topics = []
            for cid, ch in sorted(summary.channels.items(), key=lambda kv: kv[1].topic):
                schema = summary.schemas.get(ch.schema_id)
                name = schema.name if schema else "-"
                if name == "foxglove.CompressedImage":
                    image_topics.append(ch.topic)
                lines.append(f"  {ch.topic:28s} {name:32s} {ch.message_encoding:9s} "
                             f"{stats.channel_message_counts.get(cid, 0):8d}")
            for topic in image_topics:
                for _, _, _, msg in reader.iter_decoded_messages(topics=[topic]):
                    img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
                    shape = "undecodable" if img is None else f"{img.shape[1]}x{img.shape[0]}x{img.shape[2]}"
                    lines.append(f"  image {topic}: {shape} {msg.format}")
                    break
            for name in sorted(m.name for m in summary.metadata_indexes):
                lines.append(f"  metadata: {name}")
            for a in sorted(summary.attachment_indexes, key=lambda a: a.name):
                lines.append(f"  attachment: {a.name} ({a.media_type}, {a.data_size} bytes)")
    except McapError as exc:
        raise DataError(path, f"not a readable MCAP file: {exc}") from None
    return "\n".join(lines)


def run(args) -> int:
    print(summarize(args.file))
    return 0
