# The paper's comparison (Section 4.6, Table 4) on the authors' real iCub data: every model of
# the comparison, ten seeds each, on the MVAE study's split (../params.yaml). One params file
# per model (<model>.yaml); each model gets its own prepared data, since the training cases
# differ (complete only, or the four cases of Table 1). The MVAE itself is the study's own
# train / evaluate stages (../dvc.yaml), read here through its metrics.
# Run: ./run.sh (dvc repro, with the total wall time printed).
vars:
  - models: [vae, vae_aug, droniou, droniou_aug, ffnets, ffnets_mean, poe, mopoe]

stages:
  prepare:
    foreach: ${models}
    do:
      cmd: python -m pipeline prepare --params ${item}.yaml --out-dir runs/${item}/data
      deps:
        - ../../../../shared/data/zambelli2019/final_database_train.mat
        - ../../../pipeline/dataset
      params:
        - ${item}.yaml:
            - data
            - cases
      outs:
        - runs/${item}/data/train.parquet
        - runs/${item}/data/test.parquet
        - runs/${item}/data/prepare.json:
            cache: false
  train:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline train --params ${item}.yaml --train runs/${item}/data/train.parquet
        --test runs/${item}/data/test.parquet --out-dir runs/${item}/models --live-dir runs/${item}/dvclive
      deps:
        - runs/${item}/data/train.parquet
        - runs/${item}/data/test.parquet
        - ../../../pipeline/models
        - ../../../pipeline/training
      params:
        - ${item}.yaml:
            - model
            - train
            - cases
      outs:
        - runs/${item}/models
        - runs/${item}/dvclive:
            cache: false
  evaluate:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline evaluate --params ${item}.yaml --test runs/${item}/data/test.parquet
        --models runs/${item}/models --metrics runs/${item}/reports/metrics.json --table runs/${item}/reports/table.md
      deps:
        - runs/${item}/data/test.parquet
        - runs/${item}/models
        - ../../../pipeline/evaluation
      params:
        - ${item}.yaml:
            - evaluate
            - cases
      metrics:
        - runs/${item}/reports/metrics.json:
            cache: false
      outs:
        - runs/${item}/reports/table.md:
            cache: false
  compare:
    cmd: >-
      python -m pipeline compare
      --model mvae=../reports/metrics.json
      --model vae=runs/vae/reports/metrics.json
      --model vae_aug=runs/vae_aug/reports/metrics.json
      --model droniou=runs/droniou/reports/metrics.json
      --model droniou_aug=runs/droniou_aug/reports/metrics.json
      --model ffnets=runs/ffnets/reports/metrics.json
      --model ffnets_mean=runs/ffnets_mean/reports/metrics.json
      --model poe=runs/poe/reports/metrics.json
      --model mopoe=runs/mopoe/reports/metrics.json
      --out ../reports/comparison.md --json ../reports/comparison.json --chart ../reports/comparison.svg
    deps:
      - ../reports/metrics.json
      - runs/vae/reports/metrics.json
      - runs/vae_aug/reports/metrics.json
      - runs/droniou/reports/metrics.json
      - runs/droniou_aug/reports/metrics.json
      - runs/ffnets/reports/metrics.json
      - runs/ffnets_mean/reports/metrics.json
      - runs/poe/reports/metrics.json
      - runs/mopoe/reports/metrics.json
      - ../../../pipeline/evaluation/compare.py
    metrics:
      - ../reports/comparison.json:
          cache: false
    outs:
      - ../reports/comparison.md:
          cache: false
      - ../reports/comparison.svg:
          cache: false
