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
    queries: dict[tuple[str, str, str], list[str]] = field(default_factory=dict)  # view -> its contents' rules
    legends: dict[tuple[str, str, str], dict] = field(default_factory=dict)  # view -> PlotLegend fields set
    clears: dict[str, list[dict[str, int]]] = field(default_factory=dict)  # entity -> times of each Clear
    application_id: str = ""
    recording_id: str = ""

    @property
    def entities(self) -> set[str]:
        return set(self.rows) | self.static

    def selected(self, view: tuple[str, str, str]) -> set[str]:
        """The entities with data the view can draw, among those its contents select."""
        kind, _, origin = view
        drawn = DRAWN.get(kind)
        return {e for e in select(self.queries.get(view, [DEFAULT_QUERY]), origin, self.entities)
                if drawn is None or any(c.split(":", 1)[0] in drawn for c in self.components.get(e, ()))}


# what each kind of view draws (archetypes); a view of another kind is not checked
DRAWN = {"TimeSeries": {"Scalars"}, "TextLog": {"TextLog"},
         "2D": {"Points2D", "LineStrips2D", "Boxes2D", "EncodedImage", "Image"},
         "3D": {"Points3D", "LineStrips3D", "Mesh3D", "Transform3D", "Boxes3D"}}
DEFAULT_QUERY = "+ $origin/**"  # a view's contents when the blueprint gives none


def _rule(expr: str, origin: str) -> tuple[bool, list[str], bool]:
    """One query expression -> (include, path parts, subtree)."""
    expr = expr.strip()
    include = not expr.startswith("-")
    path = expr.lstrip("+-").strip().replace("$origin", origin.strip("/"))
    subtree = path.endswith("/**") or path == "**"
    path = path[:-3] if path.endswith("/**") else ("" if path == "**" else path)
    parts = [p for p in path.split("/") if p]
    if any("*" in p for p in parts):
        raise ValueError(f"query {expr!r}: rerun supports '*' only as a final '/**'")
    return include, parts, subtree


def select(queries, origin: str, entities) -> set[str]:
    """The entities a view's contents select, by rerun's rules (docs: Entity Queries): a rule
    ``+ path`` or ``- path`` matches that entity, ``path/**`` the entity and its subtree,
    ``$origin`` is the view's origin; of the rules that match an entity the most specific (the
    deepest path, and an exact path before a subtree at the same path) wins, the last one of
    equal specificity; an entity no rule matches is left out. A '*' elsewhere is an error
    (rerun selects nothing with it)."""
    rules = [_rule(q, origin) for q in queries]
    out = set()
    for ent in entities:
        parts = [p for p in ent.split("/") if p]
        best, verdict = None, False
        for include, path, subtree in rules:
            if parts[:len(path)] != path or (not subtree and len(parts) != len(path)):
                continue
            key = (len(path), not subtree)
            if best is None or key >= best:
                best, verdict = key, include
        if verdict:
            out.add(ent)
    return out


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
                if "Clear:is_recursive" in names:
                    batch = chunk.to_record_batch()
                    times = {t: batch.column(t).to_pylist() for t in chunk.timeline_names}
                    out.clears.setdefault(ent, []).extend(
                        {t: v[i] for t, v in times.items()} for i in range(chunk.num_rows))
        out.rows = dict(rows)
        bps = reader.blueprints()
        out.blueprints = len(bps)
        for bp in bps:
            views, queries, legends = {}, {}, {}
            for chunk in reader.stream(store=bp):
                batch = chunk.to_record_batch()
                names = batch.schema.names
                if chunk.entity_path.endswith("/PlotLegend"):  # at <view entity>/PlotLegend
                    for row in batch.to_pylist():
                        legends.setdefault(chunk.entity_path.rsplit("/", 1)[0], {}).update(
                            {k.split(":", 1)[1]: (v[0] if isinstance(v, list) and v else v)
                             for k, v in row.items() if k.startswith("PlotLegend:")})
                if "ViewBlueprint:space_origin" in names:
                    for row in batch.to_pylist():
                        kind, name, origin = (row.get(f"ViewBlueprint:{k}") or [""] for k in
                                              ("class_identifier", "display_name", "space_origin"))
                        views[chunk.entity_path] = (kind[0], name[0], origin[0])
                if "ViewContents:query" in names:  # at <view entity>/ViewContents
                    for row in batch.to_pylist():
                        queries[chunk.entity_path.rsplit("/", 1)[0]] = list(row["ViewContents:query"] or [])
            for ent, view in sorted(views.items(), key=lambda kv: kv[1]):
                out.views.append(view)
                out.queries[view] = queries.get(ent, [DEFAULT_QUERY])
                if ent in legends:
                    out.legends[view] = legends[ent]
        return out
    except DataError:
        raise
    except Exception as exc:  # rerun raises its own types on a damaged file
        raise DataError(path, f"not a readable rerun recording ({type(exc).__name__}: {exc})") from None
