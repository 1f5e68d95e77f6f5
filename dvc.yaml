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
