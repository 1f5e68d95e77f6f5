"""What the page and its figures read beyond the recordings' inputs (pipeline/report/inputs.py):
the babbling's frames for the self-exploration figure, the sound scale of normalisation.json,
and the imitation runs' key presses. Kept apart from inputs.py and series.py, which the
recordings stages depend on."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.report import inputs as I


def babbling_frames(path) -> pd.DataFrame:
    """The babbling's frames table (sample, cycle, q, v, u, p, s in physical units)."""
    from pipeline.dataset import frames as frames_table

    columns = [c for f in ("q", "v", "u", "p", "s") for c in frames_table.columns(f)]
    return I._read(path, ["sample", "cycle", *columns], "frames")


def sound_scale(normalisation_path) -> float | None:
    """The note that sound 1.0 stands for (normalisation.json's metadata ``highest_note``):
    on the [-1, 1] scale, -1 is silent and x > -1 is the MIDI note x * highest_note."""
    import json
    from pathlib import Path

    try:
        meta = json.loads(Path(normalisation_path).read_text()).get("metadata", {})
        return float(meta["highest_note"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def key_presses(notes_path, observed_path, traj) -> dict:
    """target -> {"demonstrated": [(s, note)], "played": {controller: [(s, note)]}}: note-ons
    in seconds from the run's (the target's) start. Played: the imitate stage's notes table;
    demonstrated: the observed table's note-ons, from the first sample where the target's hand
    is tracked in both eyes (where the imitation target starts). Missing files: no keys."""
    from pathlib import Path

    out: dict = {}
    if notes_path and Path(notes_path).exists():
        notes = I.notes(notes_path)
        for (target, ctrl), g in notes.groupby(["target", "controller"]):
            out.setdefault(str(target), {"demonstrated": [], "played": {}})["played"][str(ctrl)] = \
                list(zip(g["time"].astype(float), g["note"].astype(int)))
    if observed_path and Path(observed_path).exists():
        from pipeline.perception.observed import read_observed

        df, meta = read_observed(observed_path)
        name = meta.get("agent") or Path(observed_path).stem
        seen = np.isfinite(df[[f"v.{v}" for v in I.V]].to_numpy(float)).all(1)
        if seen.any() and isinstance(meta.get("notes"), list):
            t0 = float(df["time"].to_numpy(float)[int(np.argmax(seen))])
            out.setdefault(str(name), {"demonstrated": [], "played": {}})["demonstrated"] = [
                (float(n["time"]) - t0, int(n["note"])) for n in meta["notes"] if "time" in n and "note" in n]
    targets = set(traj["target"].astype(str)) if traj is not None else set(out)
    return {t: k for t, k in out.items() if t in targets}
