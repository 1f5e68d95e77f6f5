"""Reading a recording back: its index, and its messages decoded (protobuf and JSON channels).

Every reader of an MCAP recording goes through here (summary, track, babbling-stats, the
observed agents), so a damaged file is handled once:

- A complete file is read through its summary (the seeking reader), every chunk's CRC and the
  summary's CRC checked: a byte that changed is a DataError naming the file, never a wrong value.
- A file whose end is missing or damaged (a capture killed mid-write, a copy cut short, a
  summary that fails its CRC) is read as MCAP's own readers do without a summary: record by
  record from the start (the stream reader), up to the first record that is incomplete or
  damaged. Its complete messages are recovered, with a warning saying how many were lost
  (each channel numbers its messages 1, 2, 3...; the capture's metadata says how many samples
  it took). A file with no message left is a DataError.
"""

from __future__ import annotations

import json
import logging
import os
import struct
import zlib
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.reader import FOOTER_SIZE, SeekingReader
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import MAGIC_SIZE, StreamReader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from pipeline.errors import DataError
from pipeline.io import check_input

log = logging.getLogger(__name__)

EVENT_TOPICS = {"/midi"}  # topics with messages at events, not one per sample


class JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], Any] | None:
        if message_encoding == "json":
            return json.loads
        return None


def decoders() -> list:
    return [ProtobufDecoderFactory(), JsonDecoderFactory()]


@dataclass
class Index:
    """What a recording holds: from its summary, or rebuilt from the records recovered."""

    path: str
    schemas: dict  # id -> Schema
    channels: dict  # id -> Channel
    counts: dict  # channel id -> messages
    metadata: dict  # name -> {key: value}
    attachments: list  # (name, media_type, size)
    chunk_count: int
    start_ns: int
    end_ns: int
    recovered: bool = False  # read without its summary (see the module's docstring)
    lost: int | None = None  # messages lost (recovered only); None: unknown
    lost_at_least: int = 0
    stopped: str = ""  # why the recovery stopped reading
    in_order: bool = True  # messages in log-time order in the file (recovered only)
    size: int = 0

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def topics(self) -> dict:
        """topic -> Channel."""
        return {c.topic: c for c in self.channels.values()}

    def schema_name(self, channel) -> str | None:
        s = self.schemas.get(channel.schema_id)
        return s.name if s is not None else None


def _damage(exc: BaseException) -> str:
    if isinstance(exc, EndOfFile) or (isinstance(exc, struct.error) and "unpack requires" in str(exc)):
        return "the file ends inside a record (truncated)"
    if isinstance(exc, RecordLengthLimitExceeded):  # the limit is the file's size
        return f"a record is longer than the rest of the file: truncated or damaged ({exc})"
    text = str(exc).splitlines()[0][:160] if str(exc) else ""
    return f"{type(exc).__name__}{': ' + text if text else ''}"


def _summary_ok(f, size: int) -> bool:
    """The footer is there and the summary section's CRC holds."""
    if size < 2 * MAGIC_SIZE + FOOTER_SIZE:
        return False
    f.seek(size - MAGIC_SIZE)
    if f.read(MAGIC_SIZE) != b"\x89MCAP0\r\n":
        return False
    f.seek(size - MAGIC_SIZE - FOOTER_SIZE)
    raw = f.read(FOOTER_SIZE)
    opcode, length, summary_start, _, crc = struct.unpack("<BQQQI", raw)
    if opcode != 0x02 or length != 20 or not (0 < summary_start < size - MAGIC_SIZE - FOOTER_SIZE):
        return False
    if crc == 0:
        return True
    f.seek(summary_start)
    body = f.read(size - MAGIC_SIZE - 4 - summary_start)
    return zlib.crc32(body) == crc


_CACHE: dict = {}


def _key(path) -> tuple:
    st = os.stat(path)
    return (os.path.abspath(path), st.st_ino, st.st_size, st.st_mtime_ns)


def index(path, what: str = "MCAP recording") -> Index:
    """The recording's index (see the module's docstring); a DataError if it has none."""
    path = check_input(path, what)
    key = _key(path)
    if key in _CACHE:
        return _CACHE[key]
    try:
        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            if f.read(MAGIC_SIZE) != b"\x89MCAP0\r\n":
                raise DataError(path, f"not an MCAP file (no MCAP magic bytes at its start); expected an {what}")
            if _summary_ok(f, size):
                idx = _from_summary(path, f, size)
            else:
                idx = None
        if idx is None:
            idx = _recover(path, size)
    except DataError:
        raise
    except (OSError, MemoryError) as exc:
        if isinstance(exc, OSError) and exc.filename is None:
            raise DataError(path, f"cannot be read ({exc.strerror or exc})") from None
        if isinstance(exc, MemoryError):
            raise DataError(path, "damaged: a record claims more memory than there is") from None
        raise
    except Exception as exc:  # the mcap reader raises many types on a damaged file
        raise DataError(path, f"not a readable MCAP file, damaged ({_damage(exc)})") from None
    _CACHE.clear()
    _CACHE[key] = idx
    return idx


def _from_summary(path, f, size: int) -> Index | None:
    f.seek(0)
    reader = SeekingReader(f, validate_crcs=True, record_size_limit=size)
    summary = reader.get_summary()
    if summary is None or summary.statistics is None:
        return None  # nothing indexed: read it record by record
    stats = summary.statistics
    metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    for c in summary.channels.values():
        if c.schema_id != 0 and c.schema_id not in summary.schemas:
            raise DataError(path, f"damaged: channel '{c.topic}' names schema {c.schema_id}, which the file lacks")
    return Index(str(path), dict(summary.schemas), dict(summary.channels), dict(stats.channel_message_counts),
                 metadata, [(a.name, a.media_type, a.data_size) for a in summary.attachment_indexes],
                 stats.chunk_count, stats.message_start_time, stats.message_end_time, size=size)


def _stream(f, size: int):
    """Every record the stream reader gets, chunks broken up, then ('end', why) at the first
    record that is incomplete or damaged (or None at a complete end)."""
    reader = StreamReader(f, validate_crcs=True, record_size_limit=size)
    it = reader.records
    while True:
        try:
            record = next(it)
        except StopIteration:
            yield ("end", None)
            return
        except Exception as exc:
            yield ("end", _damage(exc))
            return
        yield record
        if isinstance(record, Footer):
            yield ("end", None)
            return


def _expected_samples(metadata: dict) -> int | None:
    for name in ("babble", "observe"):
        rec = metadata.get(name) or {}
        for k in ("params", "scene"):
            try:
                value = json.loads(rec.get(k, "{}")).get("samples")
            except (json.JSONDecodeError, AttributeError, TypeError):
                value = None
            if isinstance(value, int) and value > 0:
                return value
        if str(rec.get("samples", "")).isdigit():
            return int(rec["samples"])
    return None


def _recover(path, size: int) -> Index:
    schemas, channels, counts, metadata, attachments = {}, {}, {}, {}, []
    max_seq: dict[int, int] = {}
    start = end = None
    last, in_order, why = -1, True, None
    with open(path, "rb") as f:
        for record in _stream(f, size):
            if isinstance(record, tuple):
                why = record[1]
                break
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata):
                metadata[record.name] = dict(record.metadata)
            elif isinstance(record, Attachment):
                attachments.append((record.name, record.media_type, len(record.data)))
            elif isinstance(record, Message):
                if record.channel_id not in channels:
                    why = f"a message names channel {record.channel_id}, which the file lacks"
                    break
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                max_seq[record.channel_id] = max(max_seq.get(record.channel_id, 0), record.sequence)
                t = record.log_time
                start = t if start is None else min(start, t)
                end = t if end is None else max(end, t)
                in_order &= t >= last
                last = max(last, t)
    if not counts:
        raise DataError(path, f"not a readable MCAP file: no complete message before the damage "
                              f"({why or 'the file has no summary and no message'})")
    samples = _expected_samples(metadata)
    gaps = sum(max(0, max_seq[c] - counts[c]) for c in counts)  # numbered, but not recovered
    lost = None
    at_least = gaps
    if samples is not None:
        lost = sum(max(0, (samples if ch.topic not in EVENT_TOPICS else max_seq.get(cid, 0)) - counts.get(cid, 0))
                   for cid, ch in channels.items())
        lost = max(lost, gaps)
    else:
        top = max(max_seq.values())
        at_least = max(gaps, sum(max(0, top - counts.get(cid, 0)) for cid, ch in channels.items()
                                 if ch.topic not in EVENT_TOPICS))
    idx = Index(str(path), schemas, channels, counts, metadata, attachments, 0, start, end, recovered=True,
                lost=lost, lost_at_least=at_least, stopped=why or "the summary section is missing or damaged",
                in_order=in_order, size=size)
    events = sorted(ch.topic for ch in channels.values() if ch.topic in EVENT_TOPICS)
    after = f" (and any on {', '.join(events)} after the last one recovered: events are not counted ahead)" if events else ""
    lost_text = (f"{lost} messages lost{after}" if lost is not None
                 else f"at least {at_least} messages lost (the number expected is unknown)")
    log.warning("%s: no intact summary (%s): recovered %d complete messages, %s", path, idx.stopped,
                idx.message_count, lost_text)
    return idx


def iter_raw(path, topics=None) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """(channel, schema, message) in log-time order, of the given topics (None: every one)."""
    idx = index(path)
    wanted = None if topics is None else set(topics)
    try:
        with open(path, "rb") as f:
            if not idx.recovered:
                reader = SeekingReader(f, validate_crcs=True, record_size_limit=idx.size)
                for schema, channel, message in reader.iter_messages(topics=None if wanted is None else list(wanted),
                                                                     log_time_order=True):
                    yield channel, schema, message
                return
            out = _recovered_messages(f, idx, wanted)
            if not idx.in_order:
                out = iter(sorted(out, key=lambda m: m[2].log_time))
            yield from out
    except DataError:
        raise
    except Exception as exc:
        raise DataError(path, f"not a readable MCAP file, damaged ({_damage(exc)})") from None


def _recovered_messages(f, idx: Index, wanted):
    for record in _stream(f, idx.size):
        if isinstance(record, tuple):
            return
        if isinstance(record, Message):
            channel = idx.channels.get(record.channel_id)
            if channel is None:
                return
            if wanted is None or channel.topic in wanted:
                yield channel, idx.schemas.get(channel.schema_id), record


def iter_messages(path, topics=None) -> Iterator[tuple[str, int, Any]]:
    """(topic, log_time ns, decoded message) in log-time order. A message that does not decode
    is a DataError naming the topic and the time."""
    cache: dict[int, Callable] = {}
    factories = decoders()
    for channel, schema, message in iter_raw(path, topics):
        decode = cache.get(channel.id)
        if decode is None:
            for factory in factories:
                decode = factory.decoder_for(channel.message_encoding, schema)
                if decode is not None:
                    break
            if decode is None:
                raise DataError(path, f"topic '{channel.topic}': no decoder for encoding "
                                      f"'{channel.message_encoding}'", column=channel.topic)
            cache[channel.id] = decode
        try:
            decoded = decode(message.data)
        except Exception as exc:
            raise DataError(path, f"topic '{channel.topic}': message at {message.log_time} ns does not decode "
                                  f"({type(exc).__name__})", column=channel.topic) from None
        yield channel.topic, message.log_time, decoded
