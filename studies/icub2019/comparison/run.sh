#!/usr/bin/env bash
# The comparison study: this folder is its own DVC project (not part of the main `dvc repro`).
# First the MVAE study's stages it reads (studies/icub2019/dvc.yaml, in the main project: the
# splits, the MVAE's metrics), then dvc repro of this folder's stages, with the total wall time
# printed at the end. Run from anywhere; extra arguments go to both dvc repro (e.g. --force).
set -euo pipefail
cd "$(dirname "$0")"
start=$(date +%s)
(cd ../../.. && dvc repro studies/icub2019/dvc.yaml "$@")
dvc repro dvc.yaml "$@"
end=$(date +%s)
echo "comparison study: total wall time $((end - start)) s ($(( (end - start) / 60 )) min $(( (end - start) % 60 )) s)"
