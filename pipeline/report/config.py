"""The `report:` section of params.yaml (recordings, figures, the report page), validated."""

from __future__ import annotations

from dataclasses import dataclass

from pipeline import params as P

SECTION = "report"


@dataclass(frozen=True)
class ReportConfig:
    # reconstruction.rrd and the reconstruction figure: which named cases (params.yaml `cases`)
    reconstruction_cases: tuple[str, ...] = ("complete", "vision_only")
    # the reconstruction figure: rows [start, stop) of the test table (one contiguous run reads best)
    figure_rows: tuple[int, ...] = (0, 160)
    # tracking.rrd: the first N samples of the babbling recording, images re-encoded as JPEG
    tracking_samples: int = 200
    jpeg_quality: int = 80
    # prediction.rrd: multi-step rollouts logged (every `multi_step_every`-th start; 1 = all)
    multi_step_every: int = 1
    # the multi-step figure: which rollout (index into the self source's starts, in order)
    multi_step_start: int = 0
    # figures
    dpi: int = 110
    # imitation.rrd: links drawn in 3D (their visual meshes, posed per step from the replayed q)
    arm_links: tuple[str, ...] = ("r_shoulder_3", "r_elbow_1", "r_forearm", "r_wrist_1", "r_hand")
    meshes: bool = True  # false: a point and axes per link instead of its mesh


def from_params(raw: dict, source: str = "params.yaml") -> ReportConfig:
    cfg = P.from_dict(ReportConfig, raw.get(SECTION), SECTION, source)
    cases = raw.get("cases") or {}
    for i, c in enumerate(cfg.reconstruction_cases):
        P.require(c in cases, f"{SECTION}.reconstruction_cases[{i}]",
                  f"unknown case '{c}'; expected one of {sorted(cases)}", source)
    P.require(len(cfg.reconstruction_cases) > 0, f"{SECTION}.reconstruction_cases", "expected at least one case", source)
    P.require(len(cfg.figure_rows) == 2 and 0 <= cfg.figure_rows[0] < cfg.figure_rows[1], f"{SECTION}.figure_rows",
              "expected [start, stop] with 0 <= start < stop", source)
    P.require(cfg.tracking_samples >= 1, f"{SECTION}.tracking_samples", "expected an integer >= 1", source)
    P.require(1 <= cfg.jpeg_quality <= 100, f"{SECTION}.jpeg_quality", "expected an integer in [1, 100]", source)
    P.require(cfg.multi_step_every >= 1, f"{SECTION}.multi_step_every", "expected an integer >= 1", source)
    P.require(cfg.multi_step_start >= 0, f"{SECTION}.multi_step_start", "expected an integer >= 0", source)
    P.require(cfg.dpi >= 30, f"{SECTION}.dpi", "expected an integer >= 30", source)
    P.require(len(cfg.arm_links) > 0, f"{SECTION}.arm_links", "expected at least one link name", source)
    return cfg
