stages:
  prepare:
    cmd: python -m pipeline prepare --params params.yaml --out-dir data
    deps:
      - ${data.train_mat}
      - ../../pipeline/dataset
    params:
      - data
      - cases
    outs:
      - data/train.parquet
      - data/test.parquet
      - data/prepare.json:
          cache: false
  train:
    cmd: python -m pipeline train --params params.yaml --train data/train.parquet --test data/test.parquet --out-dir models --live-dir dvclive
    deps:
      - data/train.parquet
      - data/test.parquet
      # the MVAE's own files: adding another model to the registry does not retrain it
      - ../../pipeline/models/mvae.py
      - ../../pipeline/models/base.py
      - ../../pipeline/models/losses.py
      - ../../pipeline/training
    params:
      - model
      - train
      - cases
    outs:
      - models
      - dvclive:
          cache: false
  evaluate:
    cmd: python -m pipeline evaluate --params params.yaml --test data/test.parquet --models models --metrics reports/metrics.json --table reports/table.md
    deps:
      - data/test.parquet
      - models
      - ../../pipeline/evaluation
    params:
      - evaluate
      - cases
    metrics:
      - reports/metrics.json:
          cache: false
    outs:
      - reports/table.md:
          cache: false
