# The full comparison on the simulated data: every model of studies/icub2019/comparison (the
# recipes, one params file per model) and the pipeline's MVAE (../../params.yaml), ten seeds
# each, on the pipeline's own simulated dataset and split (../../params.yaml: dataset).
# Not part of the main pipeline's default run: run it with ./run.sh.
comparison:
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
  jobs: 2              # seeds trained at once (the machine's two cores)
  epochs_scale: 1.0    # the recipes' epochs as they are
  eval_every:          # held-out scores in dvclive at the last epoch only
