"""The paper's reference numbers (Zambelli et al. 2019, the real iCub), in one place.

Every module that sets ours beside the paper's reads them here; each names its source (table,
row). MSE% throughout: mean squared error on the [-1, 1] scale / 4 * 100 (pipeline.metrics).
A leaf: it imports nothing of the project.
"""

from __future__ import annotations

# Table 2: reconstruction MSE% per modality, median, Q1, Q3 over the paper's 10 trainings;
# rows "complete" (all modalities in) and "vision only" (v_t and v_{t-1} in)
TABLE2: dict[str, dict[str, tuple[float, float, float]]] = {
    "complete": {"q": (0.46, 0.45, 0.48), "v": (0.05, 0.04, 0.07), "p": (2.35, 1.74, 3.66),
                 "s": (3.35, 0.70, 4.18), "u": (1.29, 0.67, 1.60)},
    "vision_only": {"q": (1.39, 1.37, 1.44), "v": (0.05, 0.03, 0.06), "p": (9.42, 9.07, 10.44),
                    "s": (3.95, 3.35, 4.18), "u": (2.32, 2.29, 2.37)},
}

# Table 4 (comparison with other methods): forward model, inverse model, imitation; median,
# Q1, Q3 (MSE%) over 10 trainings, one row per method
TABLE4: dict[str, dict[str, tuple[float, float, float]]] = {
    "mvae": {"forward_model": (1.13, 0.96, 1.22), "inverse_model": (2.31, 2.28, 2.34), "imitation": (1.52, 1.45, 1.67)},
    "vae": {"forward_model": (19.37, 12.48, 35.39), "inverse_model": (22.65, 12.47, 49.08), "imitation": (8.43, 6.86, 9.16)},
    "vae_aug": {"forward_model": (1.75, 1.63, 1.82), "inverse_model": (3.31, 3.24, 3.73), "imitation": (1.76, 1.72, 1.81)},
    "droniou": {"forward_model": (2.36, 2.07, 2.61), "inverse_model": (5.72, 5.66, 5.77), "imitation": (3.56, 3.22, 3.71)},
    "droniou_aug": {"forward_model": (1.09, 1.06, 1.12), "inverse_model": (3.03, 2.91, 3.06), "imitation": (1.45, 1.43, 1.47)},
    "ffnets": {"forward_model": (0.51, 0.49, 0.53), "inverse_model": (0.24, 0.23, 0.26), "imitation": (3.39, 3.04, 3.64)},
}
# Table 4's rows: the methods they name (Section 4.6)
TABLE4_NAMES: dict[str, str] = {
    "mvae": "MVAE (the paper's model)", "vae": "vanilla VAE", "vae_aug": "vanilla VAE + augmentation",
    "droniou": "Droniou et al. 2015", "droniou_aug": "Droniou et al. 2015 + augmentation",
    "ffnets": "independent forward and inverse models",
}

# Table 3's row labels of the modalities
TABLE3_LABELS: dict[str, str] = {"q": "Joint pos.", "v": "Vision", "p": "Touch", "s": "Sound", "u": "Motor c."}

# Table 3 (accuracy summary): per task and measure, (MSE%, the error in units the paper gives
# beside it). Reconstruction rows repeat Table 2's medians; the Cartesian baseline's imitation
# is Section 4.4's text.
TABLE3: dict[str, dict[str, tuple[float, str]]] = {
    "reconstruction_complete": {"q": (0.46, "≈ 1.29 deg"), "v": (0.05, "≈ 1.85 px"), "p": (2.35, ""),
                                "s": (3.35, ""), "u": (1.29, "≈ 2.16 deg/s")},
    "reconstruction_partial": {"q": (1.39, "≈ 2.24 deg"), "v": (0.05, "≈ 1.85 px"), "p": (9.42, ""),
                               "s": (3.95, ""), "u": (2.32, "≈ 2.89 deg/s")},
    "prediction_self": {"one_step": (0.21, "< 4 px"), "multi_step_50": (0.42, "< 5 px after 50 steps")},
    "prediction_others": {"piano_human": (0.64, "≈ 6 px"), "free_motion": (0.69, "≈ 6 px")},
    "imitation": {"babbling": (0.48, "≈ 5 px"), "piano_human": (0.13, "≈ 3 px"),
                  "babbling_cartesian": (1.07, "")},
}

# Table 3's reconstruction rows as numbers: (MSE%, the error in units) per modality, for the
# rows "complete" and "from vision only" where the paper gives both; deg (q), px (v), deg/s (u)
TABLE3_UNITS: dict[str, tuple[tuple[float, float], ...]] = {
    "q": ((0.46, 1.29), (1.39, 2.24)),
    "v": ((0.05, 1.85),),
    "u": ((1.29, 2.16), (2.32, 2.89)),
}

# Table 3's prediction rows, MSE% on the 4 v dimensions: of self (one step; 50 steps) and of
# others (one step: the piano demonstration; free motion, the paper's Imperial-PRL-KSC)
PREDICTION: dict[str, dict[str, float]] = {
    "self": {k: TABLE3["prediction_self"][k][0] for k in ("one_step", "multi_step_50")},
    "others": {k: TABLE3["prediction_others"][k][0] for k in ("piano_human", "free_motion")},
}

# Table 3's imitation rows (and Section 4.4's Cartesian baseline), MSE% on the 4 v dimensions
IMITATION: dict[str, dict[str, float]] = {
    "babbling": {"model": TABLE3["imitation"]["babbling"][0], "cartesian": TABLE3["imitation"]["babbling_cartesian"][0]},
    "piano_human": {"model": TABLE3["imitation"]["piano_human"][0]},
}

# The real iCub's babbling, measured for this project on the authors' published test file
# (sequential recording at 4 Hz, 1487 samples): lag-k autocorrelation averaged over a block's
# channels; sign changes of each joint's velocity command; shares of samples with touch / with
# a note sounding; one-step MSE% of v of hold still / constant velocity. (value, source)
AUTHORS_RECORDING = "the authors' sequential recording (4 Hz, 1487 samples)"
REAL_BABBLING: dict[str, tuple[float | tuple[float, float], str]] = {
    "autocorrelation_lag1.u": (0.951, AUTHORS_RECORDING),
    "autocorrelation_lag1.v": (0.958, AUTHORS_RECORDING),
    "autocorrelation_lag1.q": (0.957, AUTHORS_RECORDING),
    "autocorrelation_lag5.u": (0.09, AUTHORS_RECORDING),
    "sign_change_interval.u": ((5.6, 5.9), AUTHORS_RECORDING + ", per joint"),
    "share.touch": ((0.17, 0.22), AUTHORS_RECORDING),
    "share.sound": ((0.04, 0.10), AUTHORS_RECORDING),
    "hold_mse_percent.v": (0.252, AUTHORS_RECORDING),
    "constant_velocity_mse_percent.v": (0.190, AUTHORS_RECORDING),
}
