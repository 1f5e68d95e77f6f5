#!/usr/bin/env bash
# The comparison study: dvc repro of this folder's stages (and of the MVAE study's stages they
# read), with the total wall time printed at the end. Run from anywhere.
set -euo pipefail
cd "$(dirname "$0")"
start=$(date +%s)
dvc repro dvc.yaml "$@"
end=$(date +%s)
echo "comparison study: total wall time $((end - start)) s ($(( (end - start) / 60 )) min $(( (end - start) % 60 )) s)"
