# The paper's MVAE trained and scored on the authors' real iCub data (Tables 2 and 4, and the
# prediction of self of Table 3). Without data.test_mat: k-fold validation on the training file
# (fold_<k>); with it: all of the training file against the test file (split "test").
stages:
  fetch:
    cmd: python -m pipeline fetch --params params.yaml --out-dir data/external/zambelli2019 --manifest data/external/fetch.json
    deps:
      - ../../pipeline/dataset/fetch.py
      - ../../pipeline/params.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
      - ../../pipeline/layout.py
    params:
      - data.source
    outs:
      - data/external/zambelli2019/final_database_train.mat
      - data/external/fetch.json
  prepare:
    cmd: python -m pipeline prepare --params params.yaml --out-dir data
    deps:
      - ${data.train_mat}
      - ../../pipeline/dataset
      - ../../pipeline/models
      - ../../pipeline/layout.py
      - ../../pipeline/params.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
    params:
      - data
      - cases
    outs:
      - data/splits
      - data/prepare.json
  train:
    cmd: python -m pipeline train --params params.yaml --splits data/splits --out-dir models --live-dir dvclive
    deps:
      - ../../pipeline/workers.py
      - data/splits
      - ../../pipeline/models
      - ../../pipeline/training
      - ../../pipeline/dataset
      - ../../pipeline/metrics.py
      - ../../pipeline/layout.py
      - ../../pipeline/params.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
      - ../../pipeline/paper.py
    params:
      - data.validation
      - model
      - train
      - cases
    outs:
      - models
      - dvclive
  evaluate:
    cmd: >-
      python -m pipeline evaluate --params params.yaml --splits data/splits --models models
      --metrics reports/metrics.json --table reports/table.md --headline metrics.json --rows window
    deps:
      - ../../pipeline/workers.py
      - ../../pipeline/capture/__init__.py
      - ../../pipeline/capture/reading.py
      - data/splits
      - models
      - ../../pipeline/evaluation
      - ../../pipeline/models
      - ../../pipeline/training
      - ../../pipeline/dataset
      - ../../pipeline/perception
      - ../../pipeline/layout.py
      - ../../pipeline/params.py
      - ../../pipeline/io.py
      - ../../pipeline/errors.py
      - ../../pipeline/seeds.py
      - ../../pipeline/metrics.py
      - ../../pipeline/paper.py
    params:
      - evaluate
      - cases
    # cached, as every output git ignores (data/, dvclive/, models/, reports/ here), so that
    # `dvc checkout` and `dvc pull` bring them back; only the git-kept metrics.json is not
    outs:
      - reports/metrics.json
      - reports/table.md
    metrics:
      # the headline cells, small and kept in git, so that `dvc exp show` compares experiments
      - metrics.json:
          cache: false
