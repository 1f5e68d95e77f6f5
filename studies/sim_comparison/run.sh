#!/usr/bin/env bash
# The ten-seed comparison on the simulated data: dvc repro of this folder's stages (and of the
# pipeline's stages they read: babble, track), with the total wall time printed at the end.
# Run from anywhere; extra arguments go to dvc repro (e.g. --force).
set -euo pipefail
cd "$(dirname "$0")"
start=$(date +%s)
dvc repro dvc.yaml "$@"
end=$(date +%s)
echo "simulated comparison: total wall time $((end - start)) s ($(( (end - start) / 60 )) min $(( (end - start) % 60 )) s)"
