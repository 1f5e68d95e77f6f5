#!/usr/bin/env bash
# The ten-seed comparison on the simulated data: this folder is its own DVC project (not part of
# the main `dvc repro`). First the pipeline's stages it reads (babble, track: the frames, in the
# main project), then dvc repro of this folder's stages, with the total wall time printed at the
# end. Run from anywhere; extra arguments go to both dvc repro (e.g. --force).
set -euo pipefail
cd "$(dirname "$0")"
start=$(date +%s)
(cd ../.. && dvc repro track "$@")
dvc repro dvc.yaml "$@"
end=$(date +%s)
echo "simulated comparison: total wall time $((end - start)) s ($(( (end - start) / 60 )) min $(( (end - start) % 60 )) s)"
