"""`python -m pipeline babble`: motor babbling in PyBullet, recorded to one MCAP file."""

from __future__ import annotations

import argparse
import json
import logging

from tqdm import tqdm

from pipeline.capture import config
from pipeline.capture.record import capture_to, versions

log = logging.getLogger("pipeline.babble")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default="params.yaml", help="params file (its babble: section)")
    parser.add_argument("--out", default="data/raw/babbling.mcap", help="MCAP file to write")


def run(args) -> int:
    cfg = config.load(args.params)
    log.info("params %s", json.dumps(cfg.to_dict(), sort_keys=True))
    log.info("seed %d; %d samples at %g Hz (%.0f s simulated)", cfg.seed, cfg.samples,
             cfg.sample_rate, cfg.samples / cfg.sample_rate)
    log.info("versions %s", json.dumps(versions(), sort_keys=True))
    with tqdm(total=cfg.samples, unit="sample", desc="babble") as bar:
        stats = capture_to(cfg, args.out, progress=bar.update)
    shares = stats.shares()
    log.info("wrote %s: %d samples in %.1f s (%.1f samples/s); hand in both eyes %.1f%%, "
             "touch %.1f%%, sound %.1f%%, clipped commands %.1f%%, %d notes played",
             args.out, stats.samples, stats.seconds, stats.samples / stats.seconds,
             100 * shares["both_in_view"], 100 * shares["touch"], 100 * shares["sound"],
             100 * shares["clipped"], stats.note_ons)
    return 0
