stages:
  babble:
    cmd: python -m pipeline babble
    deps:
      - pipeline/simulation
      - pipeline/capture
    params:
      - babble
    outs:
      - data/raw/babbling.mcap
  train:
    cmd: python -m pipeline train --params params.yaml --train data/processed/train.parquet --test data/processed/test.parquet --out models/mvae.pt --live-dir dvclive
    deps:
      - data/processed/train.parquet
      - data/processed/test.parquet
      - pipeline/models
      - pipeline/training
    params:
      - model
      - train
      - cases
    outs:
      - models/mvae.pt
      - dvclive:
          cache: false
  evaluate:
    cmd: python -m pipeline evaluate --params params.yaml --test data/processed/test.parquet --models models/mvae.pt --normalisation data/processed/normalisation.json --metrics reports/metrics/reconstruction.json --table reports/tables/reconstruction.md
    deps:
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - models/mvae.pt
      - pipeline/evaluation
    params:
      - evaluate
      - cases
    metrics:
      - reports/metrics/reconstruction.json:
          cache: false
    outs:
      - reports/tables/reconstruction.md:
          cache: false
