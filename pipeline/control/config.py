"""The `imitate:` section of params.yaml, validated into a frozen dataclass."""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.params import from_dict, require

SECTION = "imitate"
COMMANDS = ("u_prev", "u_t", "ramp")
PIANO_STARTS = ("nearest", "babbling_start")
REFINE_STARTS = ("inverse", "memory")
REFINE_BOUNDS = ("babbled", "speed")
CARTESIAN_POINTS = ("end_effector", "calibrated", "hand_centre")


@dataclass(frozen=True)
class ImitateConfig:
    seed: int = 0  # picks the babbling segments
    segments: int = 6  # held-out babbling trajectories (contiguous runs of the test split)
    segment_steps: int = 50  # control steps per segment (steps + 1 samples)
    # which of the model's reconstructed commands is sent (docs/imitation.md):
    # u_prev: the command that moved the arm from t-1 to t in the training pairs;
    # u_t: the command at arrival; ramp: from u_prev towards u_t over the sample, at control_rate
    command: str = "u_prev"
    # the model's command times this gain before it is sent; 1.0 is the paper's loop (the model's
    # command as it comes). A diagnosis knob: the loop's undershoot measured with it (docs/imitation.md)
    command_gain: float = 1.0
    # Gauss-Newton steps refining the model's command with its own forward model (the
    # previous_only case): the command whose predicted v_t is the target; 0 = the paper's loop
    # (the inverse's command as it comes). docs/imitation.md "The piano"
    refine: int = 0
    # the refinement's posture prior (px^2 per deg^2; 0: none): the command is also asked to end the
    # sample near the babbled posture that saw the hand nearest the target (PostureMemory, from the
    # training frames), which keeps the arm where the model was trained; refine_start: the
    # Gauss-Newton start, the model's inverse command or that posture's command
    posture_prior: float = 0.0
    posture_neighbours: int = 30  # babbled frames nearest the target in v, of which the nearest posture
    # the recalled posture: the single babbled frame of lowest cost (0), or a local linear fit q(v)
    # through the `posture_fit` frames of lowest cost, evaluated at the target (ridge on its slope)
    posture_fit: int = 0
    unpin: bool = False  # lift before moving sideways: a hand stalled in contact below the target is aimed up first (loop.Unpin)
    posture_ridge: float = 1.0
    refine_start: str = "inverse"
    # the heard notes: in a step where the demonstration strikes a note, the memory recalls only
    # babbled postures that held that note down (touch on, the note sounding): the robot plays
    # what it sees *and hears*; false: vision only (docs/imitation.md "The heard notes")
    hear_notes: bool = False
    refine_bound: str = "babbled"  # each refined command cut to the babbled command range (babbled) or the arm's speed limit (speed)
    trust_std: float | None = None  # px: the forward case's term weighs (trust_std / its predicted std)^2 where that std is larger; null: always 1
    press_prior: float | None = None  # the posture prior's weight in a step that hears a note (px^2 per deg^2); null: posture_prior
    memory_reference: bool = True  # also run the model-free `memory` controller (that posture, no model) beside
    compare_commands: bool = True  # also run the model with the other commands on the babbling targets
    piano_start: str = "nearest"  # q of the training frame whose v is nearest the target's first v, or babbling_start
    # the Cartesian baseline's placed point: end_effector (iKin's palm frame r_hand_dh_frame, the
    # paper's baseline), calibrated (the point the tracked v triangulates to, estimated from the
    # babbling's encoders and tracked v) or hand_centre (the tracked point's true place: an oracle);
    # the other two run beside as cartesian_<point> (docs/imitation.md)
    cartesian_point: str = "end_effector"
    ik_iterations: int = 60  # damped least squares iterations per target
    ik_damping: float = 0.02  # m, DLS damping
    ik_tolerance: float = 0.06  # m: a larger IK residual is an unreachable target (cartesian: skipped)
    reach_margin: float = 0.10  # m beyond the farthest hand point of the joint box: out of reach
    max_skipped: int = 20  # consecutive skipped target steps after which a run stops
    image_margin: float = 0.0  # px: a target closer than this to the border counts as out of the image
    jobs: int = 2  # processes running the repetitions x target kinds (each run's noise is named: any order gives the same)


def from_params(raw: dict, source: str = "params.yaml") -> ImitateConfig:
    cfg = from_dict(ImitateConfig, raw.get(SECTION), SECTION, source)
    require(cfg.seed >= 0, f"{SECTION}.seed", "expected an integer >= 0", source)
    require(cfg.segments >= 1, f"{SECTION}.segments", "expected an integer >= 1", source)
    require(cfg.segment_steps >= 2, f"{SECTION}.segment_steps", "expected an integer >= 2", source)
    require(cfg.command in COMMANDS, f"{SECTION}.command", f"expected one of {list(COMMANDS)}", source)
    require(cfg.command_gain > 0, f"{SECTION}.command_gain", "expected a number > 0 (1.0: the model's command as it is)",
            source)
    require(isinstance(cfg.refine, int) and 0 <= cfg.refine <= 20, f"{SECTION}.refine",
            "expected an integer in 0-20 (Gauss-Newton steps; 0: the model's inverse as it comes)", source)
    require(isinstance(cfg.posture_prior, (int, float)) and cfg.posture_prior >= 0, f"{SECTION}.posture_prior",
            "expected a number >= 0 (px^2 per deg^2; 0: no posture prior)", source)
    require(isinstance(cfg.posture_neighbours, int) and cfg.posture_neighbours >= 1, f"{SECTION}.posture_neighbours",
            "expected an integer >= 1 (babbled frames)", source)
    require(isinstance(cfg.posture_fit, int) and not isinstance(cfg.posture_fit, bool) and 0 <= cfg.posture_fit <= cfg.posture_neighbours,
            f"{SECTION}.posture_fit", "expected an integer from 0 (the nearest frame) to imitate.posture_neighbours", source)
    require(isinstance(cfg.posture_ridge, (int, float)) and not isinstance(cfg.posture_ridge, bool) and cfg.posture_ridge >= 0,
            f"{SECTION}.posture_ridge", "expected a number >= 0", source)
    require(cfg.refine_start in REFINE_STARTS, f"{SECTION}.refine_start", f"expected one of {list(REFINE_STARTS)}",
            source)
    require(cfg.refine >= 1 or (cfg.posture_prior == 0 and cfg.refine_start == "inverse"), f"{SECTION}.posture_prior",
            "a posture prior or refine_start: memory acts in the refinement: set imitate.refine >= 1", source)
    require(isinstance(cfg.hear_notes, bool), f"{SECTION}.hear_notes", "expected true or false", source)
    require(isinstance(cfg.unpin, bool), f"{SECTION}.unpin", "expected true or false", source)
    require(not cfg.hear_notes or cfg.posture_prior > 0 or cfg.refine_start == "memory", f"{SECTION}.hear_notes",
            "the heard notes act through the posture memory: set imitate.posture_prior > 0 (or refine_start: memory)",
            source)
    require(cfg.refine_bound in REFINE_BOUNDS, f"{SECTION}.refine_bound", f"expected one of {list(REFINE_BOUNDS)}",
            source)
    require(cfg.trust_std is None or (isinstance(cfg.trust_std, (int, float)) and cfg.trust_std > 0),
            f"{SECTION}.trust_std", "expected a number > 0 (px) or null (no weighting)", source)
    require(cfg.press_prior is None or (isinstance(cfg.press_prior, (int, float)) and cfg.press_prior >= 0),
            f"{SECTION}.press_prior", "expected a number >= 0 (px^2 per deg^2) or null (posture_prior's)", source)
    require(cfg.piano_start in PIANO_STARTS, f"{SECTION}.piano_start", f"expected one of {list(PIANO_STARTS)}", source)
    require(cfg.cartesian_point in CARTESIAN_POINTS, f"{SECTION}.cartesian_point",
            f"expected one of {list(CARTESIAN_POINTS)}", source)
    require(cfg.ik_iterations >= 1, f"{SECTION}.ik_iterations", "expected an integer >= 1", source)
    require(cfg.ik_damping > 0, f"{SECTION}.ik_damping", "expected a number > 0", source)
    require(cfg.ik_tolerance > 0, f"{SECTION}.ik_tolerance", "expected a number > 0 (m)", source)
    require(cfg.reach_margin >= 0, f"{SECTION}.reach_margin", "expected a number >= 0 (m)", source)
    require(cfg.max_skipped >= 1, f"{SECTION}.max_skipped", "expected an integer >= 1", source)
    require(cfg.jobs >= 1, f"{SECTION}.jobs", "expected an integer >= 1 (processes)", source)
    require(cfg.image_margin >= 0, f"{SECTION}.image_margin", "expected a number >= 0 (px)", source)
    return cfg
