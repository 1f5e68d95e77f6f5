# The paper's MVAE trained and scored on the authors' real iCub data.
# Paths are relative to this folder (DVC runs the stages from here).
data:
  # the authors' training file (7380 x 56), as the fetch stage brings it in (source: below)
  train_mat: data/external/zambelli2019/final_database_train.mat
  # their sequential test file (1487 x 28) in the same folder. Set: ten seeds train on all of
  # train_mat and the test file is scored (rows 100-1099 and all rows). null: validation below.
  test_mat:
  # Without a test file: k folds of the training file. by: fragments re-chains the shuffled
  # samples in time (a sample's t-1 half is another's t half) and holds out whole fragments, so
  # that no held-out sample has a neighbour in time in training (docs/departures.md).
  validation:
    folds: 5
    seeds_per_fold: 2   # the first seeds of train.seeds, trained on every fold: 5 x 2 = 10 trainings
    by: fragments       # or samples: a random k-fold of shuffled samples (it flatters: see docs)
    seed: 0
  # where the fetch stage gets the files: the folders in local first (relative to this file),
  # else the authors' public repository at the pinned commit; either way the sha256 must match
  source:
    repository: ImperialCollegeLondon/Zambelli2019_RAS_multimodal_VAE
    commit: 4c74aaab1b96d1522206b26beeceb6420abba83f
    folder: matlab/database
    local:                                       # beside the checkout, where this project's machines keep it
    - ../../../shared/data/zambelli2019
    files:                                       # name: sha256
      final_database_train.mat: 
        f8666bae1ffaab7ba3cf65bad20343a68e80d879e0ff9afe786734adc074b3a3

# The paper's Table 1: named masks (present blocks). train: false drops a case from the
# augmentation (the evaluation still uses all four to build its inputs).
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
  activation: elu        # the paper: relu; its 2-unit touch/sound layers die at our learning rate
  sample_latent: false   # the authors sample z while training; the mean trains faster and scores better
  init: torch            # PyTorch's default; the authors' narrow uniform trains slower (docs/departures.md)

train:
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  jobs: 2               # processes; the trainings of a process train as one batched graph (batch_seeds)
  batch_seeds: true
  epochs: 1000
  batch_size: 256
  lr: 0.002
  lr_schedule: cosine
  nll_beta: 0.5          # 0 is the paper's plain Gaussian NLL, 1 the squared error's gradient (docs/departures.md)
  weight_decay: 0.0
  # denoising: jitter on the observed inputs, decaying with the learning rate; none on the
  # complete case, whose inputs are its targets (chosen on the validation folds: docs/results.md)
  input_noise: 0.25
  input_noise_schedule: lr
  input_noise_cases:
    complete: 0.0
  kl:
    schedule: constant   # the paper: beta = 0; the authors' code: linear, start 1, end 0, epochs 1000
    start: 0.0
  eval_every: 50

evaluate:
  window:                # rows 100-1099 of a sequential test file, the authors' window
  - 100
  - 1100
