"""params files that survive `dvc exp run -S`: DVC rewrites the file it overrides (through
hydra and ruamel), which reflows inline lists and drops or moves the comments it cannot place.
Each params file is written in the form that rewrite keeps: an override changes its own line
and nothing else, comments included."""

from __future__ import annotations

import difflib
import shutil

import pytest

from tests.conftest import ROOT

FILES = {"params.yaml": ["train.epochs=123", "model.latent=16", "train.kl.end=0.5", "train.threads=2"],
         "studies/icub2019/params.yaml": ["train.epochs=123", "data.validation.folds=4"],
         "studies/sim_comparison/params.yaml": ["comparison.epochs_scale=0.5"]}


@pytest.mark.parametrize("name", sorted(FILES))
def test_an_override_changes_its_own_line_only(name, tmp_path):
    from dvc.utils.hydra import apply_overrides

    for override in FILES[name]:
        path = tmp_path / "params.yaml"
        shutil.copy(ROOT / name, path)
        before = path.read_text().splitlines()
        apply_overrides(str(path), [override])
        after = path.read_text().splitlines()
        changed = [d for d in difflib.unified_diff(before, after, lineterm="", n=0)
                   if d[:1] in "+-" and not d.startswith(("+++", "---"))]
        key, value = override.split("=")
        leaf = key.split(".")[-1]
        assert len(changed) == 2, f"{name}: -S {override} changed more than its line: {changed}"
        assert changed[0].lstrip("-").strip().startswith(f"{leaf}:")
        assert changed[1].lstrip("+").strip().startswith(f"{leaf}: {value}")
        # ...and back: the file as it was, byte for byte
        apply_overrides(str(path), [f"{key}={before[[i for i, l in enumerate(before) if l.strip().startswith(f'{leaf}:')][0]].split(':', 1)[1].split('#')[0].strip()}"])
        assert path.read_text().splitlines() == before
