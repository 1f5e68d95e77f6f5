"""Reading a babbling recording back: decoders for its protobuf and JSON channels."""

from __future__ import annotations

import json
from typing import Any, Callable, Iterator

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory


class JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], Any] | None:
        if message_encoding == "json":
            return json.loads
        return None


def decoders() -> list:
    return [ProtobufDecoderFactory(), JsonDecoderFactory()]


def iter_messages(path, topics=None) -> Iterator[tuple[str, int, Any]]:
    """(topic, log_time ns, decoded message) in log-time order."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=decoders())
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=True):
            yield channel.topic, message.log_time, decoded
