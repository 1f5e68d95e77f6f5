babble:
  seed: 0
  samples: 4000          # stereo samples (16.7 min simulated at 4 Hz)
  sample_rate: 4.0       # Hz, as the paper's dataset (7380 samples in ~30 min)
  control_rate: 40.0     # Hz, velocity command updates
  physics_rate: 240.0    # Hz
  cycle_length: 2.5      # s, one half sine of each joint's velocity per cycle (10 samples), as the real robot's recording
  u_max: 13.0            # deg/s, cap on a cycle's amplitude (out_and_back: a full crossing of a 20-deg box needs 12.6)
  sine: half             # one half sine per cycle: u = a sin(pi t / cycle_length); full: one period
  pattern: out_and_back  # cycles go home and out in turn, as the real robot's (docs/simulation.md); random: a ~ U(-u_max, u_max)
  home:                  # out_and_back: the home posture, per joint a fraction of its box (0 = low limit, 1 = high)
    shoulder_pitch: 1.0  # arm lowered
    shoulder_roll: 0.5
    shoulder_yaw: 0.5
    elbow: 1.0           # flexed
  reach:                 # out_and_back: an outward cycle's share of the way from home to the box's far end
  - 0.55
  - 1.0
  joint_limits:          # deg, babbling range: commands are clipped to it; +-10 deg about the start pose (the robot's ~19 deg per joint)
    shoulder_pitch:
    - -45.0
    - -25.0
    shoulder_roll:
    - 25.0
    - 45.0
    shoulder_yaw:
    - -10.0
    - 10.0
    elbow:
    - 40.0
    - 60.0
  eye_tilt: 25.0         # deg down from the head's gaze
  eye_version: 15.0      # deg to the robot's right
  near_plane: 0.05       # m, past the head shell
  far_plane: 3.0         # m
  keyboard_position:                       # m, world, centre of the key tops: the real robot's touch and sound shares (docs/simulation.md); 12 mm lower with the fingertip
  - -0.33
  - 0.32
  - 0.015
  touch_threshold: 0.01  # on the mean of the 60 taxel activations
  fingertip:             # m, the hand link's frame: [x, y, z, radius] of a contact sphere in the hand's rigid collision shape, 14 mm under where its mesh met the keys (docs/simulation.md "The fingertip"); null: the mesh alone
  - -0.082
  - -0.002
  - -0.022
  - 0.006
  image_format: png      # png or jpeg
  jpeg_quality: 90
  parallel_render: true  # each eye in a worker process of its own (the same bytes); false: one process

# --- learning: the same code and keys as studies/icub2019/params.yaml -------------------
# The paper's Table 1: named masks (present blocks); train: false drops a case from the
# augmentation (`dvc exp run -S cases.imitation.train=false`).
cases:
  complete:
    present:
    - q_t
    - q_prev
    - v_t
    - v_prev
    - p_t
    - p_prev
    - s_t
    - s_prev
    - u_t
    - u_prev
    train: true
  previous_only:
    present:
    - q_prev
    - v_prev
    - p_prev
    - s_prev
    - u_prev
    train: true
  imitation:
    present:
    - q_prev
    - v_t
    - v_prev
    train: true
  vision_only:
    present:
    - v_t
    - v_prev
    train: true

model:
  name: mvae
  activation: elu        # the paper: relu (docs/departures.md)
  sample_latent: false   # the authors sample z while training
  init: torch            # the authors: a narrow uniform
  # the architecture (the paper's Appendix B, the authors' sizes), every layer a knob for -S
  encoder_hidden:        # per modality: its encoder's layers
    q:
    - 40
    - 20
    v:
    - 40
    - 20
    p:
    - 10
    - 5
    s:
    - 10
    - 5
    u:
    - 40
    - 20
  shared_encoder:
  - 100
  latent: 28
  shared_decoder:
  - 100
  - 70
  decoder_slices:        # the last shared-decoder layer sliced per modality (they add up to it)
    q: 20
    v: 20
    p: 5
    s: 5
    u: 20
  decoder_hidden:        # per modality: its decoder's layers (the last: the modality's width)
    q:
    - 40
    - 8
    v:
    - 40
    - 8
    p:
    - 10
    - 2
    s:
    - 10
    - 2
    u:
    - 40
    - 8
  variance_floor: 0.0001 # added to every predicted variance, as the authors'

train:
  seeds:                 # every figure is a median over these, with its range (imitation: one repetition per seed)
  - 0
  - 1
  - 2
  jobs: 3               # processes, one training at a time each (3 seeds: one process each, the 2 cores shared)
  batch_seeds: false     # true: the seeds of a process as one batched graph (the same bytes); measured here it costs 20-40 % more per seed in groups of 2-5 on this table (docs/results.md, "Time")
  epochs: 800
  batch_size: 256
  lr: 0.002
  lr_schedule: cosine
  nll_beta: 1.0          # the paper: 0, the plain Gaussian NLL
  weight_decay: 0.0
  input_noise: 0.05      # denoising jitter on observed inputs, decaying with the lr
  input_noise_schedule: lr
  input_noise_cases: {}  # per case, its own jitter (case: std), else input_noise
  input_dropout: 0.0     # share of observed inputs set to 0 per row
  threads: 1             # torch threads per training process
  executor: local        # or ray: the same trainings as Ray tasks, here or on a cluster (docs/scale.md)
  ray:
    address:             # empty: a local Ray for the run; auto or <head>:6379: join that cluster
  kl:
    schedule: constant   # the paper: beta = 0; the authors' code: linear, start 1, end 0, epochs 1000
    start: 0.0
    end: 0.0
    epochs: 0
  eval_every: 50

evaluate:
  window:
  - 100
  - 1100
track:
  # --- hand tracking and the frames table (pipeline/perception/config.py) ---
  tracker: grey_blob     # pipeline/perception/trackers.py: grey colour blob + Lucas-Kanade corners (perception/hand.py)
  touch_threshold: 0.01  # on the mean taxel activation: touch = mean > threshold
  max_chroma: 4          # hand colour: grey, max(RGB) - min(RGB) <= this
  min_value: 50          # ... and max(RGB) in [min_value, max_value]
  max_value: 250
  min_pixels: 30         # smaller grey blobs are not the hand
  max_corners: 40        # goodFeaturesToTrack in the hand window
  corner_quality: 0.01
  corner_distance: 3     # px
  reseed_below: 12       # re-seed corners when fewer survive
  lk_window: 21          # px, pyramidal Lucas-Kanade
  lk_levels: 3
  fb_threshold: 1.0      # px, forward-backward check
  window_margin: 8       # px around the hand blob
  point: centre          # v = the hand centre estimated from the blob (perception/centre.py; on the twin it helps the model, docs/perception.md); centroid = the blob's centroid; features = mean of the tracked corners (paper)
  centre_blocks: 5       # hand-centre model: the babbling cut into blocks of time ...
  centre_holdout: 0.2    # ... the last share of each held out of its fit and scored
  centre_degree: 2       # 1: linear in the blob's features; 2: with their pairwise products
  centre_ridge: 1.0      # ridge penalty (standardised features)
  centre_min_frames: 300 # calibration frames per eye at least, else v = the blob centroid
  centre_on_others: false  # the model is the robot's own hand's: other agents' hands (the glove) are tracked by their blob centroid
  noise_px: 1.2          # px per image axis, white, on the reported position: the real tracker's noise (its one-step constant-velocity MSE%; docs/simulation.md); 0 = none
  noise_seed: 0
  workers: 2             # one process per eye

# --- dataset: frames -> normalised, split, augmented train, validation, test (pipeline/dataset/build.py)
dataset:
  test_fraction: 0.2     # share of the pairs held out for testing, in (0, 1): scored once, at the end
  validation_fraction: 0.1  # share of the pairs carved from the training part for validation: the training curves, every choice
  validation_position: middle  # where in each block's training part (start, middle, end): in the middle it has training on both sides, as a test segment has
  blocks: 5              # contiguous blocks of time; the last test_fraction of each is test
  gap: 4                 # samples dropped between a training and a test pair (no shared or adjacent sample)
  highest_note: 76       # s = note / highest_note (the authors': 72, their highest note); our keyboard tops at E5 = 76
  drop_edge: false       # true: also drop pairs whose hand touches an image border
  cases:                 # augmentation cases; null = every case with train: true

# --- predict: own and others' visual trajectories from vision only (pipeline/evaluation/predict.py)
predict:
  horizons:                   # steps ahead scored (open loop: the reconstruction fed back as t-1)
  - 1
  - 5
  - 10
  - 20
  - 50
  input_case: vision_only     # seen at the start: v_t, v_prev
  shift_case: previous_only   # the t-1 blocks the fed-back reconstruction fills
  calibrate: true             # scale the predicted std per v channel to 68 % coverage of the one-step errors on the training pairs (docs/departures.md)
  # variants scored beside the model, fitted on the training pairs only (pipeline/evaluation/others_estimator.py,
  # docs/prediction.md): blend_cv, the model and constant velocity weighted by the inverse of their variances;
  # shrink_hold, the model's displacement x its precision weight; damped_cv, model-free v_k + a (v_k - v_{k-1})
  variants:
  - blend_cv
  - shrink_hold
  - damped_cv
imitate:
  # --- the model and the Cartesian baselines in a closed loop (pipeline/control/, docs/imitation.md) ---
  seed: 0                 # picks the babbling segments
  segments: 6             # held-out babbling trajectories (contiguous runs of the test split)
  segment_steps: 50       # control steps per segment, at babble.sample_rate
  command: u_prev         # the model's command sent: u_prev | u_t | ramp (docs/imitation.md: measured)
  command_gain: 1.0       # the model's command x this before it is sent; 1.0 = the paper's loop (a diagnosis knob, docs/imitation.md)
  refine: 3               # Gauss-Newton steps refining the model's command with its own forward model (cases.previous_only); 0 = the paper's loop (docs/imitation.md "The piano")
  posture_prior: 20.0     # px^2 per deg^2: ... and asking it to end the sample near the babbled posture recalled for the target (the training frames); 0 = none. Chosen on the validation windows with the memory holding none of their frames (5 / 10 / 20 / 50: 0.160 / 0.165 / 0.111 / 0.118 %, mean of 3 seeds; docs/imitation.md "The remembered posture, fitted")
  posture_neighbours: 30  # babbled frames nearest the target in v, of which the posture nearest the robot's
  posture_fit: 12         # the recalled posture: a local linear fit q(v) through the 12 lowest-cost of those frames, at the target (0: the single frame); recall 1.44 -> 0.96 px per eye median on the validation frames
  posture_ridge: 3.0      # the fit's ridge on its slope (scaled units: 10 deg, 4 px)
  unpin: true             # lift before moving sideways: a hand stalled in contact below the target is aimed up first (loop.Unpin); every controller. The memory's pinned windows 9.2-9.5 / 5.5-6.0 % -> 0.13-0.20 / 0.08-0.22 %
  refine_start: inverse   # the refinement starts from the model's inverse command (inverse) or the remembered posture's (memory)
  refine_bound: speed     # each refined command cut at the arm's speed limit (speed) or the babbled command range (babbled): the babbled range cut the presses (piano 0.104 -> 0.232 %, seed 0) and did not stop the one divergent validation window (docs/imitation.md "The heard notes")
  hear_notes: true        # in a step where the demonstration strikes a note, the memory recalls only babbled postures that held that note down: 4 -> 11-12 of 12 notes (3 seeds)
  press_prior: 200.0      # the posture prior's weight in such a step (px^2 per deg^2); 50 gave 11/11/11 notes, 200 11/12/12 (chosen on the piano: no other demonstration)
  trust_std: 2.0          # px: where the forward case's predicted std of v_t is over this, its term weighs (2 / std)^2 and the posture prior leads; null: no weighting. Chosen on the validation split's babbling windows (seed 2: 1.089 -> 0.618 %; 1.5: 0.849; seeds 0 and 1 unchanged); piano 0.238 -> 0.129 % in seed 1
  memory_reference: true  # also run `memory`, the model-free reference: the arm sent to that remembered posture, no model
  compare_commands: false # true: also run the model with the other two commands on the babbling targets
  piano_start: nearest    # nearest: q of the training frame whose v is nearest the target's first v; or babbling_start
  cartesian_point: end_effector  # the baseline's placed point: end_effector (iKin's palm frame, the paper's) | hand_centre (an oracle); the other runs beside as a reference
  ik_iterations: 60       # damped least squares
  ik_damping: 0.02        # m
  ik_tolerance: 0.06      # m: a larger IK residual = unreachable target (cartesian: step skipped); tracked-px triangulation error p95 5.9 cm
  reach_margin: 0.10      # m beyond the farthest hand point of the joint box = out of reach (both controllers)
  max_skipped: 20         # consecutive skipped target steps (5 s) after which a run stops
  image_margin: 0.0       # px: a target this close to the border counts as out of the image
  jobs: 2                 # processes for the repetitions (one per seed of models/) x targets; results do not depend on it

# --- report: rerun recordings, figures and the report page (pipeline/report/config.py) ---
report:
  reconstruction_cases:                          # reconstruction.rrd and figure: input cases drawn
  - complete
  - vision_only
  figure_rows:           # reconstruction figure: test rows [start, stop) (the first contiguous run)
  - 0
  - 160
  tracking_samples: 200  # tracking.rrd: the first N samples' stereo images
  jpeg_quality: 80       # tracking.rrd: images re-encoded as JPEG
  multi_step_every: 1    # prediction.rrd: every n-th rollout start logged
  multi_step_start: 0    # multi-step figure: which rollout of the self source
  dpi: 110
  arm_links:                                                          # imitation.rrd: links drawn in 3D
  - r_shoulder_3
  - r_elbow_1
  - r_forearm
  - r_wrist_1
  - r_hand
  meshes: true           # false: axes per link instead of its visual mesh

# --- observe: other agents seen through the robot's eyes (pipeline/capture/observe.py) ---
# Scene (eyes, renderer, image format, rates, keyboard) from babble:; the robot's arm rests out of view.
observe:
  seed: 0
  agents:
  - piano_human
  - free_motion
  piano_human:           # a person's right arm (simulation/assets/human_arm.urdf) across the keyboard
    melody:                                                   # MIDI notes asked (D C D C D D D C C C D D): the two keys the robot pressed in its babbling
    - 62
    - 60
    - 62
    - 60
    - 62
    - 62
    - 62
    - 60
    - 60
    - 60
    - 62
    - 62
    note_period: 5.0     # s per note: move, wait, press, hold, release, pause
    move_time: 1.5       # s from one key's hover point to the next
    press_time: 1.25     # s down, and again up (the robot's presses take a cycle of 2.5 s)
    hold: 0.5            # s at the bottom
    hover_height: 0.03   # m above the key tops between notes
    press_depth: 0.013   # m below the key top the fingertip aims for (key travel 0.010, sounds past 0.006)
    jitter: 0.01         # m, per note: hover height; press point along the key (half)
    lead_in: 3.0         # s
    lead_out: 3.0        # s
    shoulder_position:                      # m, world: the person's right shoulder
    - -0.73
    - 0.26
    - 0.38
    rest_position:                          # m, world: the fingertip before and after, above the melody's keys (in the robot's workspace)
    - -0.28
    - 0.25
    - 0.07
    pitch_range_deg:                # the hand's pitch allowed at a press (knuckles below horizontal)
    - -10.0
    - 40.0
    yaw_range_deg:                  # the hand's turn about the vertical allowed (0: fingers towards the robot)
    - -20.0
    - 20.0
    reference_press: 0.9 # share of key travel (a key sounds past 0.9): where the robot's hand was while its presses sounded = the hand-centre targets
    key_margin: 0.012    # m: the fingertip stays this far inside the key's ends
    reference_offset:                    # m, added to the robot's press points: the glove's tracked point then images as the robot hand's (docs/observation.md)
    - 0.0
    - 0.0
    - 0.005
  free_motion:           # a gloved hand (simulation/assets/glove.urdf) moving in the air
    duration: 90.0       # s
    path: workspace      # reaches between the robot's babbled hand positions (--babbling); sines: the path about centre below
    reach_distance:                 # m from one waypoint to the next (workspace)
    - 0.06
    - 0.20
    reach_speed: 0.03    # m/s, a reach's mean speed (minimum jerk: peaks at 1.9 x), about the robot's own hand's (workspace)
    pause:               # s still at a waypoint (workspace)
    - 0.0
    - 1.5
    workspace_tolerance: 0.02       # m: each straight reach stays this close to babbled positions (workspace)
    centre:                         # m, world: the middle of the path (sines)
    - -0.43
    - 0.15
    - 0.17
    amplitude:                      # m, largest excursion per axis (sines)
    - 0.14
    - 0.20
    - 0.10
    components: 3        # sines per axis, and per turn angle
    min_frequency: 0.02  # Hz
    max_frequency: 0.10  # Hz
    turn_deg:                       # yaw, pitch, roll excursions of the hand
    - 30.0
    - 20.0
    - 35.0
