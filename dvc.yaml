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
    cmd: >-
      python -m pipeline babbling-stats --input data/raw/babbling.mcap --frames data/processed/frames.parquet
      --real studies/icub2019/data/external/zambelli2019/final_database_train.mat --metrics reports/metrics/babbling.json
    deps:
      - data/processed/frames.parquet  # the tracked v: the v statistics are of the tracker's output, as the authors'
      # the authors' training file (the real-data study's fetch stage): the held-out checks' real side
      - studies/icub2019/data/external/zambelli2019/final_database_train.mat
      - pipeline/dataset/matfile.py
      - pipeline/dataset/fragments.py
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
      # the twin's statistics beside the real robot's: read by summarise and the report (cached:
      # git ignores reports/, so only the cache brings it back on `dvc checkout` / `dvc pull`)
      - reports/metrics/babbling.json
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
      - data/processed/validation.parquet
      - data/processed/test.parquet
      - data/processed/normalisation.json
  train:
    cmd: python -m pipeline train --params params.yaml --train data/processed/train.parquet --validation data/processed/validation.parquet --out-dir models/mvae --live-dir dvclive
    deps:
      - pipeline/dataset/frames.py
      - pipeline/workers.py
      - data/processed/train.parquet
      - data/processed/validation.parquet  # the training curves; train never reads the test split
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
      - models/mvae
      - dvclive  # cached, so that every experiment keeps its curves (dvc plots diff)
  evaluate:
    cmd: python -m pipeline evaluate --params params.yaml --test data/processed/test.parquet --models models/mvae --normalisation data/processed/normalisation.json --metrics reports/metrics/reconstruction.json --table reports/tables/reconstruction.md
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
      - models/mvae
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
      - pipeline/seeds.py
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
      python -m pipeline predict --params params.yaml --model models/mvae --test data/processed/test.parquet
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
      - models/mvae
      - data/processed/test.parquet
      - data/processed/train.parquet  # predict.calibrate: the std's scale is fitted on its pairs
      - data/processed/normalisation.json
      - data/processed/frames.parquet
      - pipeline/dataset/fragments.py
      - data/processed/others/piano_human.parquet
      - data/processed/others/free_motion.parquet
      - pipeline/evaluation/predict.py
      - pipeline/evaluation/others_estimator.py  # predict.variants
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
      - pipeline/seeds.py
      - pipeline/paper.py
    params:
      - predict
      - cases
    outs:
      - reports/metrics/prediction.json
      - reports/predictions
  imitate:
    cmd: >-
      python -m pipeline imitate --params params.yaml --model models/mvae
      --normalisation data/processed/normalisation.json --frames data/processed/frames.parquet
      --test data/processed/test.parquet --others data/processed/others/piano_human.parquet
      --metrics reports/metrics/imitation.json --out-dir reports/imitation
    deps:
      - pipeline/workers.py
      - models/mvae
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
      - pipeline/seeds.py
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
      - babble.fingertip  # the hand's contact with the keys (the same scene as the babbling's)
    outs:
      - reports/metrics/imitation.json
      - reports/imitation
  summarise:
    cmd: >-
      python -m pipeline summarise --reconstruction reports/metrics/reconstruction.json
      --prediction reports/metrics/prediction.json --imitation reports/metrics/imitation.json
      --babbling reports/metrics/babbling.json --study studies/icub2019/reports/metrics.json
      --table reports/tables/summary.md --json reports/metrics/summary.json
    deps:
      - studies/icub2019/reports/metrics.json  # the real-data study (its own dvc.yaml): the same code on the robot's data
      - reports/metrics/babbling.json
      - reports/metrics/reconstruction.json
      - reports/metrics/prediction.json
      - reports/metrics/imitation.json
      - pipeline/evaluation/summary.py
      - pipeline/capture/__init__.py
      - pipeline/capture/agents  # the observed agents' names (an unknown one is named)
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/seeds.py
      - pipeline/paper.py
      - pipeline/evaluation/scored.py  # the scored row set (reconstruction.json's `scored`)
    outs:
      - reports/metrics/summary.json
      - reports/tables/summary.md
  record_reconstruction:
    cmd: >-
      python -m pipeline record reconstruction --params params.yaml --test data/processed/test.parquet
      --model models/mvae/seed_0.pt --normalisation data/processed/normalisation.json --out reports/recordings/reconstruction.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - models/mvae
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
      --notes reports/imitation/notes.parquet --mcap data/raw/babbling.mcap --frames data/processed/frames.parquet
      --out reports/recordings/imitation.rrd
    deps:
      - pipeline/dataset/frames.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/perception/scoring.py
      - reports/imitation
      - data/raw/babbling.mcap  # the eye images behind the paths: the babbling frame nearest in joint angles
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
      - report.jpeg_quality
      - report.arm_links
      - report.meshes
    outs:
      - reports/recordings/imitation.rrd
  report:
    cmd: >-
      python -m pipeline report --params params.yaml --out reports/README.md --figures reports/figures
      --test data/processed/test.parquet --model models/mvae/seed_0.pt --normalisation data/processed/normalisation.json
      --frames data/processed/frames.parquet --reconstruction reports/metrics/reconstruction.json
      --summary reports/metrics/summary.json --comparison studies/sim_comparison/reports/comparison.json
      --comparison-params studies/sim_comparison/runs/params --tracking reports/metrics/tracking.json
      --tracking-others reports/metrics/tracking_piano_human.json reports/metrics/tracking_free_motion.json
      --prediction reports/metrics/prediction.json --one-step reports/predictions/one_step.parquet
      --multi-step reports/predictions/multi_step.parquet --imitation reports/metrics/imitation.json
      --trajectories reports/imitation/trajectories.parquet --notes reports/imitation/notes.parquet
      --observed data/processed/others/piano_human.parquet --dvclive dvclive/seed_0 --recordings reports/recordings
      --babbling reports/metrics/babbling.json --study-metrics studies/icub2019/reports/metrics.json
      --study-comparison studies/icub2019/reports/comparison.json
    # the real-data study's metrics are a dep: `dvc repro` runs the study (studies/icub2019/dvc.yaml)
    # first; its comparison and the simulated comparison (studies/sim_comparison, ten seeds, not in
    # the default run) are read when they exist (the page says how to make them)
    deps:
      - studies/icub2019/reports/metrics.json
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
      - pipeline/evaluation/scored.py
      - pipeline/perception/observed.py
      - pipeline/perception/noise.py
      - pipeline/perception/trackers.py
      - pipeline/perception/stereo.py
      - pipeline/evaluation/reconstruct.py
      - pipeline/dataset/fragments.py  # capture/statistics.py: the held-out checks re-chain the real file
      - pipeline/dataset/matfile.py
      - pipeline/dataset/normalisation.py
      - pipeline/dataset/tables.py
      - pipeline/models
      - pipeline/layout.py
      - pipeline/params.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/seeds.py
      - pipeline/paper.py
      - data/processed/test.parquet
      - data/processed/normalisation.json
      - data/processed/frames.parquet
      - data/processed/others/piano_human.parquet
      - models/mvae
      - reports/metrics/reconstruction.json
      - reports/metrics/summary.json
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
      - pipeline/evaluation/scored.py  # the scored row set (reconstruction.json's `scored`)
      - pipeline/provenance.py
      - pipeline/io.py
      - pipeline/errors.py
      - pipeline/seeds.py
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
      title: "Validation MSE% (the validation split): forward, inverse, imitation (seed 0)"
      x: step
      y:
        dvclive/seed_0/plots/metrics/heldout/forward_model.tsv: forward_model
        dvclive/seed_0/plots/metrics/heldout/inverse_model.tsv: inverse_model
        dvclive/seed_0/plots/metrics/heldout/imitation.tsv: imitation
      x_label: epoch
      y_label: MSE%
  - heldout_reconstruction:
      title: "Validation reconstruction MSE% per modality (the validation split, seed 0)"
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
