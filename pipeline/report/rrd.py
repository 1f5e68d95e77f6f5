"""What an .rrd holds, read back with rerun's own reader (``rerun.chunk.RrdReader``)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import DataError


@dataclass
class Contents:
    rows: dict[str, int] = field(default_factory=dict)  # entity -> rows on a timeline (not static)
    static: set[str] = field(default_factory=set)  # entities with static data
    timelines: dict[str, set[str]] = field(default_factory=dict)  # entity -> timelines
    components: dict[str, set[str]] = field(default_factory=dict)  # entity -> component columns
    blueprints: int = 0  # blueprint stores in the file
    views: list[tuple[str, str, str]] = field(default_factory=list)  # (kind, display name, space origin)
    application_id: str = ""
    recording_id: str = ""

    @property
    def entities(self) -> set[str]:
        return set(self.rows) | self.static


def read(path) -> Contents:
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.exists():
        raise DataError(path, "no such recording")
    try:
        reader = RrdReader(path)
        recs = reader.recordings()
        if not recs:
            raise DataError(path, "no recording store in the file")
        out = Contents(application_id=recs[0].application_id, recording_id=recs[0].recording_id)
        rows: dict[str, int] = defaultdict(int)
        for chunk in reader.stream(store=recs[0]):
            ent = chunk.entity_path.lstrip("/")
            if ent.startswith("__"):
                continue
            names = set(chunk.to_record_batch().schema.names) - {"rerun.controls.RowId"}
            out.components.setdefault(ent, set()).update(n for n in names if ":" in n)
            if chunk.is_static:
                out.static.add(ent)
            else:
                rows[ent] += chunk.num_rows
                out.timelines.setdefault(ent, set()).update(chunk.timeline_names)
        out.rows = dict(rows)
        bps = reader.blueprints()
        out.blueprints = len(bps)
        for bp in bps:
            for chunk in reader.stream(store=bp):
                batch = chunk.to_record_batch()
                if "ViewBlueprint:space_origin" not in batch.schema.names:
                    continue
                for row in batch.to_pylist():
                    kind, name, origin = (row.get(f"ViewBlueprint:{k}") or [""] for k in
                                          ("class_identifier", "display_name", "space_origin"))
                    out.views.append((kind[0], name[0], origin[0]))
        return out
    except DataError:
        raise
    except Exception as exc:  # rerun raises its own types on a damaged file
        raise DataError(path, f"not a readable rerun recording ({type(exc).__name__}: {exc})") from None
