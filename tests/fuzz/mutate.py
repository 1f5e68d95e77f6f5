"""Mutations of valid files: bytes (truncation, flips), MCAP records (chunks swapped, dropped,
messages rewritten out of order), parquet schemas (a column dropped, renamed, retyped; the
features metadata changed), and values' types and shapes (JSON, YAML, checkpoints, arrays).

Every function takes a ``numpy.random.Generator`` and returns (new bytes or object, a label)."""

from __future__ import annotations

import copy
import io
import json
import struct

import numpy as np

# --- bytes ----------------------------------------------------------------------------------


def truncate(data: bytes, rng) -> tuple[bytes, str]:
    k = int(rng.integers(0, len(data)))
    return data[:k], f"truncate@{k}"


def flip(data: bytes, rng) -> tuple[bytes, str]:
    b = bytearray(data)
    n = int(rng.integers(1, 9))
    where = sorted(int(i) for i in rng.integers(0, len(b), n))
    for i in where:
        b[i] ^= 1 << int(rng.integers(0, 8))
    return bytes(b), f"flip{n}@{where[0]}"


def byte_mutation(data: bytes, rng) -> tuple[bytes, str]:
    return (truncate if rng.random() < 0.5 else flip)(data, rng)


# --- MCAP records ---------------------------------------------------------------------------

MAGIC = b"\x89MCAP0\r\n"
CHUNK, MESSAGE_INDEX, DATA_END = 0x06, 0x07, 0x0F


def records(data: bytes) -> list[tuple[int, int, int]]:
    """The top-level records: (opcode, start, end) after the leading magic."""
    out, pos = [], len(MAGIC)
    while pos + 9 <= len(data) - len(MAGIC):
        op, length = struct.unpack_from("<BQ", data, pos)
        end = pos + 9 + length
        out.append((op, pos, end))
        pos = end
        if op == 0x02:  # footer
            break
    return out


def _chunk_groups(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of each chunk with the message indexes that follow it."""
    groups = []
    for op, start, end in records(data):
        if op == CHUNK:
            groups.append([start, end])
        elif op == MESSAGE_INDEX and groups and groups[-1][1] == start:
            groups[-1][1] = end
    return [tuple(g) for g in groups]


def swap_chunks(data: bytes, rng) -> tuple[bytes, str]:
    g = _chunk_groups(data)
    if len(g) < 2:
        return flip(data, rng)
    i, j = sorted(int(x) for x in rng.choice(len(g), 2, replace=False))
    (a0, a1), (b0, b1) = g[i], g[j]
    out = data[:a0] + data[b0:b1] + data[a1:b0] + data[a0:a1] + data[b1:]
    return out, f"swap-chunks {i},{j}"


def drop_record(data: bytes, rng) -> tuple[bytes, str]:
    recs = [r for r in records(data) if r[0] != 0x02]
    op, start, end = recs[int(rng.integers(0, len(recs)))]
    return data[:start] + data[end:], f"drop-record op {op:#x}@{start}"


def truncate_at_record(data: bytes, rng) -> tuple[bytes, str]:
    """Cut at a record boundary in the data section (a capture killed between two writes)."""
    recs = [r for r in records(data) if r[0] in (CHUNK, MESSAGE_INDEX, DATA_END)]
    op, start, _ = recs[int(rng.integers(0, len(recs)))]
    return data[:start], f"truncate-at-record {op:#x}@{start}"


def rewrite_mcap(data: bytes, rng, chunk_size: int, order: str = "shuffle") -> bytes:
    """The same recording rewritten (schemas, channels, metadata, attachments, messages) with
    its messages in another order: ``shuffle`` (all), ``reverse``; a valid MCAP file."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    msgs = [(ch.id, m) for _, ch, m in reader.iter_messages(log_time_order=True)]
    metadata = [(m.name, dict(m.metadata)) for m in make_reader(io.BytesIO(data)).iter_metadata()]
    attachments = list(make_reader(io.BytesIO(data)).iter_attachments())
    if order == "shuffle":
        msgs = [msgs[i] for i in rng.permutation(len(msgs))]
    elif order == "reverse":
        msgs = msgs[::-1]
    out = io.BytesIO()
    w = Writer(out, chunk_size=chunk_size, compression=CompressionType.ZSTD)
    w.start(profile="", library="fuzz rewrite")
    sids = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in sorted(summary.schemas.items())}
    cids = {cid: w.register_channel(c.topic, c.message_encoding, sids.get(c.schema_id, 0), dict(c.metadata))
            for cid, c in sorted(summary.channels.items())}
    for a in attachments:
        w.add_attachment(create_time=a.create_time, log_time=a.log_time, name=a.name, media_type=a.media_type,
                         data=a.data)
    for name, meta in metadata:
        w.add_metadata(name, meta)
    for cid, m in msgs:
        w.add_message(cids[cid], log_time=m.log_time, data=m.data, publish_time=m.publish_time, sequence=m.sequence)
    w.finish()
    return out.getvalue()


def mcap_mutation(data: bytes, rng) -> tuple[bytes, str]:
    r = rng.random()
    if r < 0.3:
        return truncate(data, rng)
    if r < 0.45:
        return truncate_at_record(data, rng)
    if r < 0.7:
        return flip(data, rng)
    if r < 0.8:
        return swap_chunks(data, rng)
    if r < 0.9:
        return drop_record(data, rng)
    return rewrite_mcap(data, rng, chunk_size=int(rng.choice([8_000, 40_000, 1 << 20]))), "messages-reordered"


# --- parquet schemas ------------------------------------------------------------------------


def parquet_mutation(data: bytes, rng) -> tuple[bytes, str]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    r = rng.random()
    if r < 0.3:
        return byte_mutation(data, rng)
    table = pq.read_table(io.BytesIO(data))
    names = table.column_names
    i = int(rng.integers(0, len(names)))
    col = names[i]
    meta = dict(table.schema.metadata or {})
    if r < 0.42:
        table, label = table.remove_column(i), f"drop {col}"
    elif r < 0.54:
        table, label = table.rename_columns([n if n != col else col + "_x" for n in names]), f"rename {col}"
    elif r < 0.74:
        target = [pa.string(), pa.int8(), pa.bool_(), pa.float16(), pa.float64(), pa.null(), pa.list_(pa.float32()),
                  pa.dictionary(pa.int32(), pa.string()), pa.timestamp("ns")][int(rng.integers(0, 9))]
        c = table.column(i)
        try:
            if pa.types.is_list(target):
                new = pa.array([[v] for v in c.to_pylist()], type=target)
            elif pa.types.is_null(target):
                new = pa.nulls(len(c))
            elif pa.types.is_dictionary(target):
                new = pa.array([str(v) for v in c.to_pylist()]).dictionary_encode()
            else:
                new = c.cast(target, safe=False)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
            new = pa.array([str(v) for v in c.to_pylist()])
            target = pa.string()
        table, label = table.set_column(i, col, new), f"retype {col} to {target}"
    else:
        raw = meta.get(b"pipeline", b"{}")
        try:
            pm = json.loads(raw)
        except ValueError:
            pm = {}
        choice = int(rng.integers(0, 5))
        if choice == 0:
            meta[b"pipeline"] = b"{not json"
        elif choice == 1:
            meta[b"pipeline"] = json.dumps([1, 2]).encode()
        elif choice == 2:
            meta.pop(b"pipeline", None)
        else:
            pm, where = swap_type(pm, rng)
            meta[b"pipeline"] = json.dumps(pm).encode()
            return _write_parquet(table.replace_schema_metadata(meta)), f"metadata {where}"
        table = table.replace_schema_metadata(meta)
        label = f"metadata #{choice}"
        return _write_parquet(table), label
    return _write_parquet(table.replace_schema_metadata(meta)), label


def _write_parquet(table) -> bytes:
    import pyarrow.parquet as pq

    out = io.BytesIO()
    pq.write_table(table, out)
    return out.getvalue()


# --- values: types and shapes ---------------------------------------------------------------

REPLACEMENTS = [None, "text", "", [], {}, [1, 2, 3], {"a": 1}, True, False, -1, 0, 1.5, "1e400"]


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:20]):
            yield from _paths(v, (*prefix, i))


def swap_type(obj, rng):
    """A node of a JSON-like tree replaced by a value of another type, or a key dropped, or a
    list made shorter / longer: (new tree, where)."""
    obj = copy.deepcopy(obj)
    paths = list(_paths(obj))
    path = paths[int(rng.integers(0, len(paths)))]
    what = int(rng.integers(0, 4))
    if not path:
        return REPLACEMENTS[int(rng.integers(0, len(REPLACEMENTS)))], "top level"
    parent = obj
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    where = "/".join(map(str, path))
    if what == 0 and isinstance(parent, dict):
        del parent[key]
        return obj, f"drop {where}"
    value = parent[key]
    if what == 1 and isinstance(value, list) and value:
        parent[key] = value[: int(rng.integers(0, len(value)))] if rng.random() < 0.5 else value + value[:1]
        return obj, f"resize {where}"
    new = REPLACEMENTS[int(rng.integers(0, len(REPLACEMENTS)))]
    if type(new) is type(value):
        new = [value] if not isinstance(value, list) else {"x": value}
    parent[key] = new
    return obj, f"{where} -> {json.dumps(new)}"


def json_mutation(data: bytes, rng) -> tuple[bytes, str]:
    if rng.random() < 0.3:
        return byte_mutation(data, rng)
    obj, where = swap_type(json.loads(data), rng)
    return json.dumps(obj).encode(), where


def yaml_mutation(data: bytes, rng) -> tuple[bytes, str]:
    import yaml

    if rng.random() < 0.3:
        return byte_mutation(data, rng)
    obj, where = swap_type(yaml.safe_load(data), rng)
    return yaml.safe_dump(obj, sort_keys=False).encode(), where


def checkpoint_mutation(data: bytes, rng) -> tuple[bytes, str]:
    import torch

    if rng.random() < 0.3:
        return byte_mutation(data, rng)
    payload = torch.load(io.BytesIO(data), weights_only=True)
    r = rng.random()
    if r < 0.4:
        state = payload["state_dict"]
        name = list(state)[int(rng.integers(0, len(state)))]
        t = state[name]
        k = int(rng.integers(0, 5))
        if k == 0:
            state[name] = t.reshape(-1)
        elif k == 1:
            state[name] = t.to(torch.float64)
        elif k == 2:
            state[name] = torch.cat([t.reshape(-1), t.reshape(-1)[:1]])
        elif k == 3:
            state[name] = t.tolist() if t.dim() else float(t)
        else:
            del state[name]
        label = f"state_dict {name} #{k}"
    else:
        plain = {k: v for k, v in payload.items() if k != "state_dict"}
        plain, label = swap_type(plain, rng)
        if isinstance(plain, dict):
            plain["state_dict"] = payload["state_dict"]
        payload = plain
    out = io.BytesIO()
    torch.save(payload, out)
    return out.getvalue(), label


def npy_mutation(data: bytes, rng) -> tuple[bytes, str]:
    if rng.random() < 0.4:
        return byte_mutation(data, rng)
    x = np.load(io.BytesIO(data))
    k = int(rng.integers(0, 8))
    label = ["transpose", "flatten", "3-D", "strings", "bool", "complex", "nan", "empty"][k]
    y = [x.T, x.reshape(-1), x[None], x.astype(str), x > 0, x.astype(complex), np.where(rng.random(x.shape) < 0.05, np.nan, x),
         x[:0]][k]
    out = io.BytesIO()
    np.save(out, y)
    return out.getvalue(), label


def csv_mutation(data: bytes, rng) -> tuple[bytes, str]:
    if rng.random() < 0.4:
        return byte_mutation(data, rng)
    lines = data.decode().splitlines()
    k = int(rng.integers(0, 6))
    i = int(rng.integers(1, len(lines)))
    cells = lines[i].split(",")
    j = int(rng.integers(0, len(cells)))
    if k == 0:
        cells[j] = "abc"
        lines[i] = ",".join(cells)
    elif k == 1:
        lines[i] = ",".join(cells[:-1])
    elif k == 2:
        lines[i] = ",".join(cells + ["0.1"])
    elif k == 3:
        head = lines[0].split(",")
        head[j] = head[j] + "_x"
        lines[0] = ",".join(head)
    elif k == 4:
        lines = lines[:1]
    else:
        cells[j] = ""
        lines[i] = ",".join(cells)
    return ("\n".join(lines) + "\n").encode(), ["text cell", "short row", "long row", "header renamed", "no rows",
                                                "empty cell"][k]


def mat_mutation(data: bytes, rng) -> tuple[bytes, str]:
    import scipy.io

    if rng.random() < 0.4:
        return byte_mutation(data, rng)
    x = scipy.io.loadmat(io.BytesIO(data))["final_database_train"]
    k = int(rng.integers(0, 7))
    label = ["transpose", "two variables", "renamed", "text", "complex", "3-D", "nan"][k]
    contents = [{"final_database_train": x.T}, {"a": x, "b": x}, {"other": x}, {"final_database_train": "text"},
                {"final_database_train": x.astype(complex)}, {"final_database_train": x[:, :, None].repeat(2, 2)},
                {"final_database_train": np.where(rng.random(x.shape) < 0.02, np.nan, x)}][k]
    out = io.BytesIO()
    scipy.io.savemat(out, contents)
    return out.getvalue(), label
