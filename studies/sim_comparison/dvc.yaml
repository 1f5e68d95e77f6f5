# The paper's comparison (Section 4.6, Table 4) on the simulated data, ten seeds per model:
# the models of studies/icub2019/comparison (their params files are the recipes) and the
# pipeline's MVAE (../../params.yaml), trained and scored on the pipeline's own dataset and split
# (../../params.yaml: dataset; frames from the pipeline's `track` stage). Two training tables:
# `complete` (the complete case only: vae, droniou, ffnets, ffnets_mean) and `augmented` (the
# four cases of Table 1). The schedule (seeds, epochs) is params.yaml: comparison.
# This folder is its own DVC project (`dvc init --subdir`: its .dvc/), so the main project's
# `dvc status`, `dvc checkout` and `dvc metrics` do not list these stages, which the main
# `dvc repro` does not run. What it reads from the main project (the frames, the params, the
# recipes, the pipeline's code) are plain file deps here. Run: ./run.sh (the main project's
# babble and track first, then dvc repro here, with the total wall time printed).
vars:
  - models:
      mvae: {data: augmented}
      vae: {data: complete}
      vae_aug: {data: augmented}
      droniou: {data: complete}
      droniou_aug: {data: augmented}
      ffnets: {data: complete}
      ffnets_mean: {data: complete}
      poe: {data: augmented}
      mopoe: {data: augmented}

stages:
  params:
    cmd: >-
      python -m pipeline comparison-params --params ../../params.yaml --comparison params.yaml --out-dir runs/params
      --recipe mvae=../../params.yaml
      --recipe vae=../icub2019/comparison/vae.yaml
      --recipe vae_aug=../icub2019/comparison/vae_aug.yaml
      --recipe droniou=../icub2019/comparison/droniou.yaml
      --recipe droniou_aug=../icub2019/comparison/droniou_aug.yaml
      --recipe ffnets=../icub2019/comparison/ffnets.yaml
      --recipe ffnets_mean=../icub2019/comparison/ffnets_mean.yaml
      --recipe poe=../icub2019/comparison/poe.yaml
      --recipe mopoe=../icub2019/comparison/mopoe.yaml
      --dataset complete=complete
      --dataset augmented=complete,previous_only,imitation,vision_only
    deps:
      - ../icub2019/comparison/vae.yaml
      - ../icub2019/comparison/vae_aug.yaml
      - ../icub2019/comparison/droniou.yaml
      - ../icub2019/comparison/droniou_aug.yaml
      - ../icub2019/comparison/ffnets.yaml
      - ../icub2019/comparison/ffnets_mean.yaml
      - ../icub2019/comparison/poe.yaml
      - ../icub2019/comparison/mopoe.yaml
      - ../../pipeline/comparison
      - ../../pipeline/dataset
      - ../../pipeline/models
      - ../../pipeline/layout.py
      - ../../pipeline/params.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
    params:
      - comparison
      - ../../params.yaml:
          - dataset
          - cases
          - model
          - train
          - evaluate
    outs:
      - runs/params/mvae.yaml:
          cache: false
      - runs/params/vae.yaml:
          cache: false
      - runs/params/vae_aug.yaml:
          cache: false
      - runs/params/droniou.yaml:
          cache: false
      - runs/params/droniou_aug.yaml:
          cache: false
      - runs/params/ffnets.yaml:
          cache: false
      - runs/params/ffnets_mean.yaml:
          cache: false
      - runs/params/poe.yaml:
          cache: false
      - runs/params/mopoe.yaml:
          cache: false
      - runs/params/complete.yaml:
          cache: false
      - runs/params/augmented.yaml:
          cache: false
  dataset:
    foreach: [complete, augmented]
    do:
      cmd: python -m pipeline dataset --params runs/params/${item}.yaml --frames ../../data/processed/frames.parquet --out-dir runs/data/${item}
      deps:
        - runs/params/${item}.yaml
        - ../../data/processed/frames.parquet
        - ../../pipeline/dataset
        - ../../pipeline/models
        - ../../pipeline/layout.py
        - ../../pipeline/params.py
        - ../../pipeline/io.py
        - ../../pipeline/errors.py
      outs:
        - runs/data/${item}/train.parquet
        - runs/data/${item}/validation.parquet
        - runs/data/${item}/test.parquet
        - runs/data/${item}/normalisation.json
  train:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline train --params runs/params/${key}.yaml --train runs/data/${item.data}/train.parquet
        --validation runs/data/${item.data}/validation.parquet --out-dir runs/${key}/models --live-dir runs/${key}/dvclive
      deps:
        - ../../pipeline/dataset/frames.py
        - ../../pipeline/workers.py
        - runs/params/${key}.yaml
        - runs/data/${item.data}/train.parquet
        - runs/data/${item.data}/validation.parquet
        - ../../pipeline/models
        - ../../pipeline/training
        - ../../pipeline/dataset/tables.py
        - ../../pipeline/metrics.py
        - ../../pipeline/layout.py
        - ../../pipeline/params.py
        - ../../pipeline/io.py
        - ../../pipeline/errors.py
        - ../../pipeline/paper.py
      outs:
        - runs/${key}/models
        - runs/${key}/dvclive:
            cache: false
  evaluate:
    foreach: ${models}
    do:
      cmd: >-
        python -m pipeline evaluate --params runs/params/${key}.yaml --test runs/data/${item.data}/test.parquet
        --normalisation runs/data/${item.data}/normalisation.json --models runs/${key}/models
        --metrics runs/${key}/reports/metrics.json --table runs/${key}/reports/table.md
      deps:
        - ../../pipeline/perception/centre.py
        - ../../pipeline/perception/config.py
        - ../../pipeline/perception/hand.py
        - ../../pipeline/perception/track.py
        - ../../pipeline/workers.py
        - ../../pipeline/capture/__init__.py
        - ../../pipeline/capture/reading.py
        - ../../pipeline/dataset/frames.py
        - ../../pipeline/perception/__init__.py
        - ../../pipeline/perception/observed.py
        - ../../pipeline/perception/noise.py
        - ../../pipeline/perception/trackers.py
        - ../../pipeline/perception/stereo.py
        - ../../pipeline/perception/recording.py
        - ../../pipeline/perception/scoring.py
        - runs/params/${key}.yaml
        - runs/data/${item.data}/test.parquet
        - runs/data/${item.data}/normalisation.json
        - runs/${key}/models
        - ../../pipeline/evaluation
        - ../../pipeline/models
        - ../../pipeline/training/loop.py
        - ../../pipeline/dataset/normalisation.py
        - ../../pipeline/dataset/tables.py
        - ../../pipeline/dataset/fragments.py
        - ../../pipeline/layout.py
        - ../../pipeline/params.py
        - ../../pipeline/io.py
        - ../../pipeline/errors.py
        - ../../pipeline/seeds.py
        - ../../pipeline/metrics.py
        - ../../pipeline/paper.py
      metrics:
        - runs/${key}/reports/metrics.json:
            cache: false
      outs:
        - runs/${key}/reports/table.md:
            cache: false
  compare:
    cmd: >-
      python -m pipeline compare --title "Comparison on the simulated data (paper's numbers: real iCub)"
      --model mvae=runs/mvae/reports/metrics.json
      --model vae=runs/vae/reports/metrics.json
      --model vae_aug=runs/vae_aug/reports/metrics.json
      --model droniou=runs/droniou/reports/metrics.json
      --model droniou_aug=runs/droniou_aug/reports/metrics.json
      --model ffnets=runs/ffnets/reports/metrics.json
      --model ffnets_mean=runs/ffnets_mean/reports/metrics.json
      --model poe=runs/poe/reports/metrics.json
      --model mopoe=runs/mopoe/reports/metrics.json
      --out reports/comparison.md --json reports/comparison.json --chart reports/comparison.svg
    deps:
      - runs/mvae/reports/metrics.json
      - runs/vae/reports/metrics.json
      - runs/vae_aug/reports/metrics.json
      - runs/droniou/reports/metrics.json
      - runs/droniou_aug/reports/metrics.json
      - runs/ffnets/reports/metrics.json
      - runs/ffnets_mean/reports/metrics.json
      - runs/poe/reports/metrics.json
      - runs/mopoe/reports/metrics.json
      - ../../pipeline/evaluation/compare.py
      - ../../pipeline/metrics.py
      - ../../pipeline/layout.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
      - ../../pipeline/paper.py
    metrics:
      - reports/comparison.json:
          cache: false
    outs:
      - reports/comparison.md:
          cache: false
      - reports/comparison.svg:
          cache: false
