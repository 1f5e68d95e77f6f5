"""Every reader of the project, given mutated files: each case ends in a named error (exit 2,
one `error:` line naming the file, nothing at the outputs) or a valid result; never a
traceback, a hang or a partial output (tests/fuzz/harness.py). Seeded: repeatable."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from tests.fuzz import harness, mutate


def _cases(name, seed_file, mutation, fuzz_count, fuzz_seed, tmp_path, suffix=None):
    """(case number, mutated file, out folder, label) for ``fuzz_count`` mutations of ``seed_file``."""
    data = seed_file.read_bytes()
    yield -1, seed_file, tmp_path / "seed_out", "none"  # the seed itself: a valid result
    for i in range(fuzz_count):
        rng = np.random.default_rng([fuzz_seed, zlib.crc32(name.encode()), i])
        new, label = mutation(data, rng)
        case = tmp_path / f"case{i}"
        case.mkdir(parents=True)
        path = case / f"in{suffix or seed_file.suffix}"
        path.write_bytes(new)
        yield i, path, case / "out", _kind(label)


def _kind(label: str) -> str:
    """The mutation's class, for the counts (its label names the byte, column or key)."""
    if " -> " in label or label == "top level":
        return "type-swap"
    return label.split("@")[0].split(" ")[0].rstrip("0123456789")


def _fuzz_cli(name, seed_file, mutation, argv_of, fuzz_count, fuzz_seed, tmp_path, timeout=20.0, suffix=None,
              result=None):
    """``result(path, out, outcome)``: what a valid case gave, compared with the seed's."""
    expected = None
    for i, path, out, label in _cases(name, seed_file, mutation, fuzz_count, fuzz_seed, tmp_path, suffix):
        outcome = harness.run_cli(argv_of(path, out), path, out, timeout)
        if i < 0:
            assert outcome.kind == "valid", f"{name}: the seed file fails: {outcome.detail}"
            expected = result(path, out, outcome) if result else None
            continue
        if outcome.kind == "valid" and result is not None:
            outcome = _judge(label, result(path, out, outcome), expected, outcome)
        harness.record(name, label, i, outcome)
    harness.check(name)


def _fuzz_fn(name, seed_file, mutation, fn, fuzz_count, fuzz_seed, tmp_path):
    for i, path, _, label in _cases(name, seed_file, mutation, fuzz_count, fuzz_seed, tmp_path):
        outcome = harness.run_reader(fn, path)
        if i < 0:
            assert outcome.kind == "valid", f"{name}: the seed file fails: {outcome.detail}"
            continue
        harness.record(name, label, i, outcome)
    harness.check(name)


# --- MCAP recordings: summary, track, babbling-stats ----------------------------------------

def _judge(label, got, expected, outcome):
    """A valid MCAP case: reordered messages give the seed's result; a recovered file says
    how many messages it lost."""
    if label == "messages-reordered" and got != expected:
        return harness.Outcome("wrong", "reordered messages, another result than the seed's")
    recovered = [w for w in outcome.warnings if "recovered" in w]
    if label.startswith("truncate") and not any("messages lost" in w for w in recovered):
        return harness.Outcome("wrong", f"a truncated file read without a recovery warning: {outcome.warnings}")
    return outcome


def _summary_result(path, out, outcome):
    import re  # the chunk count is the writer's choice, not the recording's

    return [re.sub(r"chunks: \S+", "", l) for l in outcome.stdout.splitlines()[1:] if "RECOVERED" not in l]


def _track_result(path, out, outcome):
    import pandas as pd

    return pd.read_parquet(out / "f.parquet").to_json()


def _stats_result(path, out, outcome):
    import json

    doc = json.loads((out / "b.json").read_text())
    doc.pop("recording")
    return doc


def test_mcap_summary(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("mcap: summary", seeds["mcap"], mutate.mcap_mutation, lambda p, out: ["summary", p],
              fuzz_count, fuzz_seed, tmp_path, result=_summary_result)


def test_mcap_track(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("mcap: track", seeds["mcap"], mutate.mcap_mutation,
              lambda p, out: ["track", "--params", seeds["track_params"], "--input", p, "--frames", out / "f.parquet",
                              "--meta-dir", out / "meta", "--metrics", out / "t.json"],
              fuzz_count, fuzz_seed, tmp_path, result=_track_result)


def test_mcap_babbling_stats(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("mcap: babbling-stats", seeds["mcap"], mutate.mcap_mutation,
              lambda p, out: ["babbling-stats", "--input", p, "--metrics", out / "b.json"],
              fuzz_count, fuzz_seed, tmp_path, result=_stats_result)


# --- parquet tables -------------------------------------------------------------------------

def test_frames_table(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("parquet: frames", seeds["frames"], mutate.parquet_mutation,
              lambda p, out: ["babbling-stats", "--input", seeds["mcap"], "--frames", p, "--metrics", out / "b.json"],
              fuzz_count, fuzz_seed, tmp_path)


def test_augmented_and_complete_tables(seeds, fuzz_count, fuzz_seed, tmp_path):
    from pipeline.dataset import tables

    _fuzz_fn("parquet: augmented", seeds["augmented"], mutate.parquet_mutation, tables.read_augmented,
             fuzz_count, fuzz_seed, tmp_path / "a")
    _fuzz_fn("parquet: complete", seeds["complete"], mutate.parquet_mutation, tables.read_complete,
             fuzz_count, fuzz_seed, tmp_path / "c")


def test_observed_table(seeds, fuzz_count, fuzz_seed, tmp_path):
    from pipeline.perception.observed import read_observed

    _fuzz_fn("parquet: observed", seeds["observed"], mutate.parquet_mutation, read_observed,
             fuzz_count, fuzz_seed, tmp_path)


def test_reconstruct_parquet_input(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("parquet: reconstruct input", seeds["complete"], mutate.parquet_mutation,
              lambda p, out: ["reconstruct", "--checkpoint", seeds["checkpoint"], "--input", p,
                              "--output", out / "r.npz"], fuzz_count, fuzz_seed, tmp_path)


# --- the authors' .mat ----------------------------------------------------------------------

def test_mat_prepare(seeds, fuzz_count, fuzz_seed, tmp_path):
    import yaml

    def argv(p, out):
        params = p.with_name("params.yaml")
        d = yaml.safe_load(seeds["study_params"].read_text())
        d["data"]["train_mat"] = str(p)
        params.write_text(yaml.safe_dump(d, sort_keys=False))
        return ["prepare", "--params", params, "--out-dir", out]

    _fuzz_cli("mat: prepare", seeds["mat"], mutate.mat_mutation, argv, fuzz_count, fuzz_seed, tmp_path)


# --- JSON: metrics, normalisation -----------------------------------------------------------

def test_metrics_json_compare(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("json: compare metrics", seeds["metrics"], mutate.json_mutation,
              lambda p, out: ["compare", "--model", f"mvae={p}", "--out", out / "c.md", "--json", out / "c.json",
                              "--chart", out / "c.svg"], fuzz_count, fuzz_seed, tmp_path)


def test_normalisation_json(seeds, fuzz_count, fuzz_seed, tmp_path):
    from pipeline.dataset.normalisation import Normalisation

    _fuzz_fn("json: normalisation", seeds["normalisation"], mutate.json_mutation, Normalisation.load,
             fuzz_count, fuzz_seed, tmp_path)


# --- YAML params ----------------------------------------------------------------------------

def test_params_yaml(seeds, fuzz_count, fuzz_seed, tmp_path):
    from pipeline import params
    from pipeline.models import check_model_params

    _fuzz_fn("yaml: params", seeds["study_params"], mutate.yaml_mutation,
             lambda p: params.load(p, check_model_params), fuzz_count, fuzz_seed, tmp_path)


def test_track_params_yaml(seeds, fuzz_count, fuzz_seed, tmp_path):
    # the main params.yaml through a stage that reads several of its sections (track:)
    from pipeline.perception import config

    _fuzz_fn("yaml: params.yaml track", seeds["dataset_params"], mutate.yaml_mutation, config.load,
             fuzz_count, fuzz_seed, tmp_path)


# --- checkpoints, rows to reconstruct -------------------------------------------------------

def test_checkpoint(seeds, fuzz_count, fuzz_seed, tmp_path):
    _fuzz_cli("checkpoint: reconstruct", seeds["checkpoint"], mutate.checkpoint_mutation,
              lambda p, out: ["reconstruct", "--checkpoint", p, "--input", seeds["npy"], "--output", out / "r.npz"],
              fuzz_count, fuzz_seed, tmp_path)


@pytest.mark.parametrize("kind", ["npy", "csv"])
def test_reconstruct_rows(seeds, kind, fuzz_count, fuzz_seed, tmp_path):
    mutation = mutate.npy_mutation if kind == "npy" else mutate.csv_mutation
    _fuzz_cli(f"{kind}: reconstruct input", seeds[kind], mutation,
              lambda p, out: ["reconstruct", "--checkpoint", seeds["checkpoint"], "--input", p,
                              "--output", out / "r.npz"], fuzz_count, fuzz_seed, tmp_path)
