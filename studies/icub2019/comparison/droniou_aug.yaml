# Droniou et al. 2015 + the paper's training (row 5)
# One model of the comparison (paper, Section 4.6 and Table 4) on the authors' real iCub data.
# Same data, splits and evaluation as ../params.yaml (the MVAE).
# Trained as the MVAE: the four cases of Table 1, no zeroing.
# the authors' files and the validation protocol: the MVAE study's, in one place
data:
  from: ../params.yaml

cases:
  complete:
    present: [q_t, q_prev, v_t, v_prev, p_t, p_prev, s_t, s_prev, u_t, u_prev]
    train: true
  previous_only:
    present: [q_prev, v_prev, p_prev, s_prev, u_prev]
    train: true
  imitation:
    present: [q_prev, v_t, v_prev]
    train: true
  vision_only:
    present: [v_t, v_prev]
    train: true

model:
  name: droniou

train:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
  jobs: 2
  epochs: 200   # 200 x 5904 rows = 1.18 M samples (a fifth of the MVAE's); fewer epochs score worse (docs/comparison.md)
  batch_size: 256
  lr: 0.002
  lr_schedule: cosine
  nll_beta: 1.0
  weight_decay: 0.0
  input_noise: 0.05
  input_noise_schedule: lr
  input_dropout: 0.0
  kl:
    schedule: constant
    start: 0.0
  eval_every: 200   # held-out scores in dvclive at the end only
  executor: local   # or ray (docs/scale.md)
  ray:
    address:

evaluate:
  window: [100, 1100]
