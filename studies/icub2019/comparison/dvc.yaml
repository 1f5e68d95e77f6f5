# The paper's comparison (Section 4.6, Table 4) on the authors' real iCub data: every model of
# the comparison, ten trainings each, on the MVAE study's splits (../dvc.yaml's prepare: the
# validation folds, or the test file when ../params.yaml sets data.test_mat). One params file
# per model (<model>.yaml); each reads its data section from ../params.yaml. A model trained on
# the complete case only takes that case's rows of the four-case tables. The MVAE itself is
# the study's own train / evaluate stages, read here through its metrics.
# This folder is its own DVC project (`dvc init --subdir`: its .dvc/), so the main project's
# `dvc status`, `dvc checkout` and `dvc metrics` do not list these stages, which the main
# `dvc repro` does not run (ten trainings of eight models: about 25 minutes of both cores).
# What it reads from the main project (the study's splits and metrics, the pipeline's code) are
# plain file deps here. Run: ./run.sh (the study's stages in the main project first, then
# dvc repro here, with the total wall time printed).
vars:
  - models: [vae, vae_aug, droniou, droniou_aug, ffnets, ffnets_mean, poe, mopoe]

stages:
  train:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline train --params ${item}.yaml --splits ../data/splits
        --out-dir runs/${item}/models --live-dir runs/${item}/dvclive
      deps:
        - ../../../pipeline/workers.py
        - ../data/splits
        - ../../../pipeline/models
        - ../../../pipeline/training
        - ../../../pipeline/dataset
        - ../../../pipeline/metrics.py
        - ../../../pipeline/layout.py
        - ../../../pipeline/params.py
        - ../../../pipeline/io.py
        - ../../../pipeline/errors.py
        - ../../../pipeline/paper.py
      params:
        - ${item}.yaml:
            - model
            - train
            - cases
        - ../params.yaml:
            - data.validation
      outs:
        - runs/${item}/models
        - runs/${item}/dvclive:
            cache: false
  evaluate:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline evaluate --params ${item}.yaml --splits ../data/splits
        --models runs/${item}/models --metrics runs/${item}/reports/metrics.json --table runs/${item}/reports/table.md
      deps:
        - ../../../pipeline/workers.py
        - ../../../pipeline/capture/__init__.py
        - ../data/splits
        - runs/${item}/models
        - ../../../pipeline/evaluation
        - ../../../pipeline/models
        - ../../../pipeline/training
        - ../../../pipeline/dataset
        - ../../../pipeline/perception
        - ../../../pipeline/capture/reading.py
        - ../../../pipeline/layout.py
        - ../../../pipeline/params.py
        - ../../../pipeline/io.py
        - ../../../pipeline/errors.py
        - ../../../pipeline/seeds.py
        - ../../../pipeline/metrics.py
        - ../../../pipeline/paper.py
      params:
        - ${item}.yaml:
            - evaluate
            - cases
      outs:
        - runs/${item}/reports/metrics.json:
            cache: false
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
      - ../../../pipeline/evaluation
      - ../../../pipeline/models
      - ../../../pipeline/training
      - ../../../pipeline/dataset
      - ../../../pipeline/perception
      - ../../../pipeline/capture/reading.py
      - ../../../pipeline/layout.py
      - ../../../pipeline/params.py
      - ../../../pipeline/io.py
      - ../../../pipeline/errors.py
      - ../../../pipeline/metrics.py
      - ../../../pipeline/paper.py
    # ../reports is the study's folder (outside this project, where the report reads it): a plain
    # output, since DVC reads metrics only inside its own project
    outs:
      - ../reports/comparison.json:
          cache: false
      - ../reports/comparison.md:
          cache: false
      - ../reports/comparison.svg:
          cache: false
