stages:
  babble:
    cmd: python -m pipeline babble
    deps:
      - pipeline/io.py
      - pipeline/workers.py
      - pipeline/simulation
      - pipeline/capture
      - pipeline/layout.py
      - pipeline/errors.py
      - pipeline/params.py
    params:
      - babble
    outs:
      - data/raw/babbling.mcap
  babbling_stats:
    cmd: python -m pipeline babbling-stats --input data/raw/babbling.mcap --frames data/processed/frames.parquet --metrics reports/metrics/babbling.json
    deps:
      - data/processed/frames.parquet  # the tracked v: the v statistics are of the tracker's output, as the authors'
      - pipeline/dataset/frames.py
      - pipeline/dataset/tables.py
      - pipeline/capture/__init__.py
      - pipeline/errors.py
      - pipeline/io.py
      - pipeline/layout.py
      - data/raw/babbling.mcap
      - pipeline/capture/statistics.py
      - pipeline/capture/reading.py
      - pipeline/paper.py
    outs:
      # the twin's statistics beside the real robot's: read by summarise and the report
      - reports/metrics/babbling.json:
          cache: false
  observe:
    cmd: python -m pipeline observe --params params.yaml --babbling data/raw/babbling.mcap --out-dir data/raw/others
    deps:
      - pipeline/workers.py
      - data/raw/babbling.mcap  # where the robot's hand is when it presses each key: the pianist presses there
      - pipeline/capture/__init__.py
      - pipeline/capture/observe.py
      - pipeline/capture/babbling.py
      - pipeline/capture/config.py
      - pipeline/capture/reading.py
      - pipeline/capture/record.py
      - pipeline/capture/mcap_io.py
      - pipeline/capture/render_worker.py
      - pipeline/capture/agents
      - pipeline/simulation
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - observe
      # the scene the recording shares with the babbling (observe.SCENE_KEYS)
      - babble.sample_rate
      - babble.control_rate
      - babble.physics_rate
      - babble.eye_tilt
      - babble.eye_version
      - babble.near_plane
      - babble.far_plane
      - babble.keyboard_position
      - babble.image_format
      - babble.jpeg_quality
    outs:
      - data/raw/others/piano_human.mcap
      - data/raw/others/free_motion.mcap
  track_others:
    foreach: ${observe.agents}  # params.yaml's list: track_others@piano_human, track_others@free_motion
    do:
      cmd: python -m pipeline track --params params.yaml --input data/raw/others/${item}.mcap --frames data/processed/others/${item}.parquet --metrics reports/metrics/tracking_${item}.json --babbling-frames data/processed/frames.parquet
      deps:
        - pipeline/workers.py
        - data/raw/others/${item}.mcap
        - data/processed/frames.parquet  # the hand-centre model (its metadata) and the babbled v range
        - pipeline/perception
        - pipeline/dataset/frames.py
        - pipeline/dataset/tables.py
        - pipeline/capture/__init__.py
        - pipeline/capture/reading.py
        - pipeline/models
        - pipeline/layout.py
        - pipeline/params.py
        - pipeline/io.py
        - pipeline/errors.py
      params:
        - track
      outs:
        - data/processed/others/${item}.parquet
        - reports/metrics/tracking_${item}.json  # diagnostics (cached); the headline: metrics/headline.json
  track:
    cmd: python -m pipeline track --params params.yaml --input data/raw/babbling.mcap --frames data/processed/frames.parquet --meta-dir data/processed/meta --metrics reports/metrics/tracking.json
    deps:
      - pipeline/workers.py
      - data/raw/babbling.mcap
      - pipeline/perception
      - pipeline/dataset/frames.py
      - pipeline/dataset/tables.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - track
    outs:
      - data/processed/frames.parquet
      - data/processed/meta
      - reports/metrics/tracking.json
  dataset:
    cmd: python -m pipeline dataset --params params.yaml --frames data/processed/frames.parquet --out-dir data/processed
    deps:
      - data/processed/frames.parquet
      - pipeline/dataset
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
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
      - pipeline/dataset/frames.py
      - pipeline/workers.py
      - data/processed/train.parquet
      - data/processed/test.parquet
      - pipeline/models
      - pipeline/training
      - pipeline/dataset/tables.py
      - pipeline/metrics.py
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
    params:
      - model
      - train
      - cases
    outs:
      - models/mvae.pt
      - dvclive  # cached, so that every experiment keeps its curves (dvc plots diff)
  evaluate:
    cmd: python -m pipeline evaluate --params params.yaml --test data/processed/test.parquet --models models/mvae.pt --normalisation data/processed/normalisation.json --metrics reports/metrics/reconstruction.json --table reports/tables/reconstruction.md
    deps:
      - pipeline/perception/centre.py
      - pipeline/perception/config.py
      - pipeline/perception/hand.py
      - pipeline/perception/track.py
      - pipeline/workers.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/dataset/frames.py
      - pipeline/perception/__init__.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/recording.py
      - pipeline/perception/scoring.py
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - models/mvae.pt
      - pipeline/evaluation
      - pipeline/models
      - pipeline/training/loop.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/dataset/fragments.py
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/metrics.py
      - pipeline/paper.py
    params:
      - evaluate
      - cases
    outs:
      - reports/metrics/reconstruction.json
      - reports/tables/reconstruction.md
  predict:
    cmd: >-
      python -m pipeline predict --params params.yaml --model models/mvae.pt --test data/processed/test.parquet
      --normalisation data/processed/normalisation.json --frames data/processed/frames.parquet
      --train data/processed/train.parquet
      --others data/processed/others/piano_human.parquet data/processed/others/free_motion.parquet
      --metrics reports/metrics/prediction.json --out-dir reports/predictions
    deps:
      - pipeline/perception/centre.py
      - pipeline/perception/config.py
      - pipeline/perception/hand.py
      - pipeline/perception/track.py
      - pipeline/workers.py
      - models/mvae.pt
      - data/processed/test.parquet
      - data/processed/train.parquet  # predict.calibrate: the std's scale is fitted on its pairs
      - data/processed/normalisation.json
      - data/processed/frames.parquet
      - pipeline/dataset/fragments.py
      - data/processed/others/piano_human.parquet
      - data/processed/others/free_motion.parquet
      - pipeline/evaluation/predict.py
      - pipeline/metrics.py
      - pipeline/perception/__init__.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/recording.py
      - pipeline/perception/scoring.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/dataset/frames.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
    params:
      - predict
      - cases
    outs:
      - reports/metrics/prediction.json
      - reports/predictions
  imitate:
    cmd: >-
      python -m pipeline imitate --params params.yaml --model models/mvae.pt
      --normalisation data/processed/normalisation.json --frames data/processed/frames.parquet
      --test data/processed/test.parquet --others data/processed/others/piano_human.parquet
      --metrics reports/metrics/imitation.json --out-dir reports/imitation
    deps:
      - pipeline/workers.py
      - models/mvae.pt
      - data/processed/normalisation.json
      - data/processed/frames.parquet
      - data/processed/test.parquet
      - data/processed/others/piano_human.parquet
      - pipeline/control
      - pipeline/simulation
      - pipeline/perception
      - pipeline/capture/__init__.py
      - pipeline/capture/babbling.py
      - pipeline/capture/config.py
      - pipeline/capture/mcap_io.py
      - pipeline/capture/reading.py
      - pipeline/capture/record.py
      - pipeline/capture/render_worker.py
      - pipeline/dataset/frames.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
    params:
      - imitate
      - cases
      - track
      - dataset.highest_note  # imitate.refine: the forward model's s_prev (note / highest_note)
      - babble.sample_rate
      - babble.control_rate
      - babble.physics_rate
      - babble.joint_limits
      - babble.eye_tilt
      - babble.eye_version
      - babble.near_plane
      - babble.far_plane
      - babble.keyboard_position
      - babble.touch_threshold
    outs:
      - reports/metrics/imitation.json
      - reports/imitation
  summarise:
    cmd: >-
      python -m pipeline summarise --reconstruction reports/metrics/reconstruction.json
      --prediction reports/metrics/prediction.json --imitation reports/metrics/imitation.json
      --babbling reports/metrics/babbling.json
      --table reports/tables/summary.md --json reports/metrics/summary.json
    deps:
      - reports/metrics/babbling.json
      - reports/metrics/reconstruction.json
      - reports/metrics/prediction.json
      - reports/metrics/imitation.json
      - pipeline/evaluation/summary.py
      - pipeline/capture/__init__.py
      - pipeline/capture/agents  # the observed agents' names (an unknown one is named)
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
    outs:
      - reports/metrics/summary.json
      - reports/tables/summary.md
  record_reconstruction:
    cmd: >-
      python -m pipeline record reconstruction --params params.yaml --test data/processed/test.parquet
      --model models/mvae.pt --normalisation data/processed/normalisation.json --out reports/recordings/reconstruction.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - models/mvae.pt
      - pipeline/report/__init__.py
      - pipeline/report/config.py
      - pipeline/report/inputs.py
      - pipeline/report/record_stage.py
      - pipeline/report/recordings.py
      - pipeline/report/series.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/perception/__init__.py
      - pipeline/perception/recording.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/simulation/__init__.py
      - pipeline/simulation/robot.py
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - cases
      - report.reconstruction_cases
    outs:
      - reports/recordings/reconstruction.rrd
  record_tracking:
    cmd: >-
      python -m pipeline record tracking --params params.yaml --mcap data/raw/babbling.mcap
      --frames data/processed/frames.parquet --out reports/recordings/tracking.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - data/raw/babbling.mcap
      - data/processed/frames.parquet
      - pipeline/report/__init__.py
      - pipeline/report/config.py
      - pipeline/report/inputs.py
      - pipeline/report/record_stage.py
      - pipeline/report/recordings.py
      - pipeline/report/series.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/perception/__init__.py
      - pipeline/perception/recording.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/simulation/__init__.py
      - pipeline/simulation/robot.py
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - report.tracking_samples
      - report.jpeg_quality
    outs:
      - reports/recordings/tracking.rrd
  record_prediction:
    cmd: >-
      python -m pipeline record prediction --params params.yaml --one-step reports/predictions/one_step.parquet
      --multi-step reports/predictions/multi_step.parquet --out reports/recordings/prediction.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - reports/predictions
      - pipeline/report/__init__.py
      - pipeline/report/config.py
      - pipeline/report/inputs.py
      - pipeline/report/record_stage.py
      - pipeline/report/recordings.py
      - pipeline/report/series.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/perception/__init__.py
      - pipeline/perception/recording.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/simulation/__init__.py
      - pipeline/simulation/robot.py
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - report.multi_step_every
    outs:
      - reports/recordings/prediction.rrd
  record_imitation:
    cmd: >-
      python -m pipeline record imitation --params params.yaml --trajectories reports/imitation/trajectories.parquet
      --notes reports/imitation/notes.parquet --out reports/recordings/imitation.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - reports/imitation
      - pipeline/report/__init__.py
      - pipeline/report/config.py
      - pipeline/report/inputs.py
      - pipeline/report/record_stage.py
      - pipeline/report/recordings.py
      - pipeline/report/series.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/perception/__init__.py
      - pipeline/perception/recording.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/simulation/__init__.py
      - pipeline/simulation/robot.py
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - report.arm_links
      - report.meshes
    outs:
      - reports/recordings/imitation.rrd
  # --- the paper's comparison (Table 4) on the simulated data, with the cheap schedule of
  # params.yaml: comparison (the full ten-seed study: studies/sim_comparison/run.sh)
  comparison_params:
    cmd: >-
      python -m pipeline comparison-params --params params.yaml --out-dir data/comparison/params
      --recipe vae=studies/icub2019/comparison/vae.yaml
      --recipe vae_aug=studies/icub2019/comparison/vae_aug.yaml
      --recipe droniou=studies/icub2019/comparison/droniou.yaml
      --recipe droniou_aug=studies/icub2019/comparison/droniou_aug.yaml
      --recipe ffnets=studies/icub2019/comparison/ffnets.yaml
      --recipe ffnets_mean=studies/icub2019/comparison/ffnets_mean.yaml
      --recipe poe=studies/icub2019/comparison/poe.yaml
      --recipe mopoe=studies/icub2019/comparison/mopoe.yaml
      --dataset complete=complete
      --dataset augmented=complete,previous_only,imitation,vision_only
    deps:
      - studies/icub2019/comparison/vae.yaml
      - studies/icub2019/comparison/vae_aug.yaml
      - studies/icub2019/comparison/droniou.yaml
      - studies/icub2019/comparison/droniou_aug.yaml
      - studies/icub2019/comparison/ffnets.yaml
      - studies/icub2019/comparison/ffnets_mean.yaml
      - studies/icub2019/comparison/poe.yaml
      - studies/icub2019/comparison/mopoe.yaml
      - pipeline/comparison
      - pipeline/dataset
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
    params:
      - comparison
      - dataset
      - cases
    outs:
      - data/comparison/params/vae.yaml:
          cache: false
      - data/comparison/params/vae_aug.yaml:
          cache: false
      - data/comparison/params/droniou.yaml:
          cache: false
      - data/comparison/params/droniou_aug.yaml:
          cache: false
      - data/comparison/params/ffnets.yaml:
          cache: false
      - data/comparison/params/ffnets_mean.yaml:
          cache: false
      - data/comparison/params/poe.yaml:
          cache: false
      - data/comparison/params/mopoe.yaml:
          cache: false
      - data/comparison/params/complete.yaml:
          cache: false
      - data/comparison/params/augmented.yaml:
          cache: false
  comparison_dataset:
    foreach: [complete, augmented]
    do:
      cmd: python -m pipeline dataset --params data/comparison/params/${item}.yaml --frames data/processed/frames.parquet --out-dir data/comparison/${item}
      deps:
        - data/comparison/params/${item}.yaml
        - data/processed/frames.parquet
        - pipeline/dataset
        - pipeline/models
        - pipeline/layout.py
        - pipeline/params.py
        - pipeline/io.py
        - pipeline/errors.py
      outs:
        - data/comparison/${item}/train.parquet
        - data/comparison/${item}/test.parquet
        - data/comparison/${item}/normalisation.json
  comparison_train:
    foreach:
      vae: {data: complete}
      vae_aug: {data: augmented}
      droniou: {data: complete}
      droniou_aug: {data: augmented}
      ffnets: {data: complete}
      ffnets_mean: {data: complete}
      poe: {data: augmented}
      mopoe: {data: augmented}
    do:
      cmd: >-
        python -m pipeline train --params data/comparison/params/${key}.yaml
        --train data/comparison/${item.data}/train.parquet --test data/processed/test.parquet
        --out-dir models/comparison/${key} --live-dir reports/comparison/${key}/dvclive
      deps:
        - pipeline/dataset/frames.py
        - pipeline/workers.py
        - data/comparison/params/${key}.yaml
        - data/comparison/${item.data}/train.parquet
        - data/processed/test.parquet
        - pipeline/models
        - pipeline/training
        - pipeline/dataset/tables.py
        - pipeline/metrics.py
        - pipeline/layout.py
        - pipeline/params.py
        - pipeline/io.py
        - pipeline/errors.py
        - pipeline/paper.py
      outs:
        - models/comparison/${key}
        - reports/comparison/${key}/dvclive
  comparison_evaluate:
    foreach: [vae, vae_aug, droniou, droniou_aug, ffnets, ffnets_mean, poe, mopoe]
    do:
      cmd: >-
        python -m pipeline evaluate --params data/comparison/params/${item}.yaml --test data/processed/test.parquet
        --normalisation data/processed/normalisation.json --models models/comparison/${item}
        --metrics reports/comparison/${item}/metrics.json --table reports/comparison/${item}/table.md
      deps:
        - pipeline/perception/centre.py
        - pipeline/perception/config.py
        - pipeline/perception/hand.py
        - pipeline/perception/track.py
        - pipeline/workers.py
        - pipeline/capture/__init__.py
        - pipeline/capture/reading.py
        - pipeline/dataset/frames.py
        - pipeline/perception/__init__.py
        - pipeline/perception/observed.py
        - pipeline/perception/noise.py
        - pipeline/perception/trackers.py
        - pipeline/perception/stereo.py
        - pipeline/perception/recording.py
        - pipeline/perception/scoring.py
        - data/comparison/params/${item}.yaml
        - data/processed/test.parquet
        - data/processed/normalisation.json
        - models/comparison/${item}
        - pipeline/evaluation
        - pipeline/models
        - pipeline/training/loop.py
        - pipeline/dataset/normalisation.py
        - pipeline/dataset/tables.py
        - pipeline/dataset/fragments.py
        - pipeline/layout.py
        - pipeline/params.py
        - pipeline/io.py
        - pipeline/errors.py
        - pipeline/metrics.py
        - pipeline/paper.py
      outs:
        - reports/comparison/${item}/metrics.json
        - reports/comparison/${item}/table.md
  comparison:
    cmd: >-
      python -m pipeline compare --title "Comparison on the simulated data (paper's numbers: real iCub)"
      --model mvae=reports/metrics/reconstruction.json
      --model vae=reports/comparison/vae/metrics.json
      --model vae_aug=reports/comparison/vae_aug/metrics.json
      --model droniou=reports/comparison/droniou/metrics.json
      --model droniou_aug=reports/comparison/droniou_aug/metrics.json
      --model ffnets=reports/comparison/ffnets/metrics.json
      --model ffnets_mean=reports/comparison/ffnets_mean/metrics.json
      --model poe=reports/comparison/poe/metrics.json
      --model mopoe=reports/comparison/mopoe/metrics.json
      --out reports/tables/comparison.md --json reports/metrics/comparison.json --chart reports/comparison/comparison.svg
    deps:
      - reports/metrics/reconstruction.json
      - reports/comparison/vae/metrics.json
      - reports/comparison/vae_aug/metrics.json
      - reports/comparison/droniou/metrics.json
      - reports/comparison/droniou_aug/metrics.json
      - reports/comparison/ffnets/metrics.json
      - reports/comparison/ffnets_mean/metrics.json
      - reports/comparison/poe/metrics.json
      - reports/comparison/mopoe/metrics.json
      - pipeline/evaluation/compare.py
      - pipeline/metrics.py
      - pipeline/layout.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
    outs:
      - reports/metrics/comparison.json
      - reports/tables/comparison.md
      - reports/comparison/comparison.svg
  report:
    cmd: >-
      python -m pipeline report --params params.yaml --out reports/README.md --figures reports/figures
      --test data/processed/test.parquet --model models/mvae.pt --normalisation data/processed/normalisation.json
      --frames data/processed/frames.parquet --reconstruction reports/metrics/reconstruction.json
      --summary reports/metrics/summary.json --comparison reports/metrics/comparison.json
      --comparison-params data/comparison/params --tracking reports/metrics/tracking.json
      --tracking-others reports/metrics/tracking_piano_human.json reports/metrics/tracking_free_motion.json
      --prediction reports/metrics/prediction.json --one-step reports/predictions/one_step.parquet
      --multi-step reports/predictions/multi_step.parquet --imitation reports/metrics/imitation.json
      --trajectories reports/imitation/trajectories.parquet --notes reports/imitation/notes.parquet
      --observed data/processed/others/piano_human.parquet --dvclive dvclive/seed_0 --recordings reports/recordings
      --babbling reports/metrics/babbling.json --study-metrics studies/icub2019/reports/metrics.json
      --study-comparison studies/icub2019/reports/comparison.json
    # the real-data study's metrics (studies/icub2019/reports/*.json) and babbling.json are read
    # when they exist: outputs of another pipeline / stage, not deps (the page says how to make them)
    deps:
      - pipeline/perception/centre.py
      - pipeline/perception/config.py
      - pipeline/perception/hand.py
      - pipeline/perception/track.py
      - pipeline/workers.py
      - pipeline/capture/__init__.py
      - pipeline/capture/reading.py
      - pipeline/capture/statistics.py
      - pipeline/dataset/frames.py
      - pipeline/perception/__init__.py
      - pipeline/perception/recording.py
      - pipeline/perception/scoring.py
      - pipeline/report
      - pipeline/metrics.py
      - pipeline/evaluation/summary.py
      - pipeline/capture/__init__.py
      - pipeline/capture/agents  # summary.py: the observed agents' names
      - pipeline/evaluation/compare.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/paper.py
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - data/processed/frames.parquet
      - data/processed/others/piano_human.parquet
      - data/comparison/params
      - models/mvae.pt
      - reports/metrics/reconstruction.json
      - reports/metrics/summary.json
      - reports/metrics/comparison.json
      - reports/metrics/tracking.json
      - reports/metrics/tracking_piano_human.json
      - reports/metrics/tracking_free_motion.json
      - reports/metrics/prediction.json
      - reports/predictions
      - reports/metrics/imitation.json
      - reports/imitation
      - dvclive
      - reports/recordings/reconstruction.rrd
      - reports/recordings/tracking.rrd
      - reports/recordings/prediction.rrd
      - reports/recordings/imitation.rrd
    params:
      - cases
      - report
      - comparison
      - train.epochs
    outs:
      - reports/README.md
      - reports/figures  # cached: every experiment keeps its figures (plots: below)
  # the headline metrics of the run, small and kept in git: `dvc exp show`, `dvc metrics diff`
  headline:
    cmd: >-
      python -m pipeline headline --reconstruction reports/metrics/reconstruction.json
      --prediction reports/metrics/prediction.json --imitation reports/metrics/imitation.json
      --tracking reports/metrics/tracking.json --out metrics/headline.json --environment metrics/environment.json
    deps:
      - reports/metrics/reconstruction.json
      - reports/metrics/prediction.json
      - reports/metrics/imitation.json
      - reports/metrics/tracking.json
      - pipeline/headline.py
      - pipeline/layout.py
      - pipeline/provenance.py
      - pipeline/io.py
      - pipeline/errors.py
    metrics:
      - metrics/headline.json:
          cache: false
    outs:
      - metrics/environment.json:
          cache: false

plots:
  - training_loss:
      title: "Training loss per epoch (seed 0)"
      x: step
      y:
        dvclive/seed_0/plots/metrics/train/loss.tsv: loss
        dvclive/seed_0/plots/metrics/train/recon.tsv: recon
      x_label: epoch
      y_label: loss
  - heldout_table4:
      title: "Held-out MSE%: forward, inverse, imitation (seed 0)"
      x: step
      y:
        dvclive/seed_0/plots/metrics/heldout/forward_model.tsv: forward_model
        dvclive/seed_0/plots/metrics/heldout/inverse_model.tsv: inverse_model
        dvclive/seed_0/plots/metrics/heldout/imitation.tsv: imitation
      x_label: epoch
      y_label: MSE%
  - heldout_reconstruction:
      title: "Held-out reconstruction MSE% per modality (seed 0)"
      x: step
      y:
        dvclive/seed_0/plots/metrics/heldout/reconstruction_complete.q.tsv: reconstruction_complete.q
        dvclive/seed_0/plots/metrics/heldout/reconstruction_complete.v.tsv: reconstruction_complete.v
        dvclive/seed_0/plots/metrics/heldout/reconstruction_partial.q.tsv: reconstruction_partial.q
        dvclive/seed_0/plots/metrics/heldout/reconstruction_partial.v.tsv: reconstruction_partial.v
      x_label: epoch
      y_label: MSE%
  - dvclive/seed_0/plots/metrics/train/lr.tsv:
      x: step
      y: lr
  - reports/figures  # the report's figures (PNG): dvc plots diff shows each experiment's
