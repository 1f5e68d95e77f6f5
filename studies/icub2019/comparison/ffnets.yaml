# Independent forward and inverse networks (row 6)
# One model of the comparison (paper, Section 4.6 and Table 4) on the authors' real iCub data.
# Same data, splits and evaluation as ../params.yaml (the MVAE).
# Trained on the complete data only with MSE; missing inputs fed as the -2 flag, as the authors' test code does.
# the authors' files and the validation protocol: the MVAE study's, in one place
data:
  from: ../params.yaml

cases:
  complete:
    present: [q_t, q_prev, v_t, v_prev, p_t, p_prev, s_t, s_prev, u_t, u_prev]
    train: true
  previous_only:
    present: [q_prev, v_prev, p_prev, s_prev, u_prev]
    train: false
  imitation:
    present: [q_prev, v_t, v_prev]
    train: false
  vision_only:
    present: [v_t, v_prev]
    train: false

model:
  name: ffnets
  missing_inputs: flag

train:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
  jobs: 2
  epochs: 400   # 400 x 1476 rows: half the samples of 200 four-case epochs; converged by then (docs/comparison.md)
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
  eval_every: 400   # held-out scores in dvclive at the end only
  executor: local   # or ray (docs/scale.md)
  ray:
    address:

evaluate:
  window: [100, 1100]
