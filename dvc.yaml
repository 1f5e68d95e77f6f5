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
  track:
    cmd: python -m pipeline track --params params.yaml --input data/raw/babbling.mcap --frames data/processed/frames.parquet --meta-dir data/processed/meta --metrics reports/metrics/tracking.json
    deps:
      - data/raw/babbling.mcap
      - pipeline/perception
      - pipeline/dataset/frames.py
      - pipeline/capture/reading.py
    params:
      - track
    outs:
      - data/processed/frames.parquet
      - data/processed/meta
    metrics:
      - reports/metrics/tracking.json:
          cache: false
  dataset:
    cmd: python -m pipeline dataset --params params.yaml --frames data/processed/frames.parquet --out-dir data/processed
    deps:
      - data/processed/frames.parquet
      - pipeline/dataset/build.py
      - pipeline/dataset/frames.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/dataset/prepare.py
    params:
      - dataset
      - cases
    outs:
      - data/processed/train.parquet
      - data/processed/test.parquet
      - data/processed/normalisation.json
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
