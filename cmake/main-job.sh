#!/usr/bin/env bash
# The main job on the default scene set: render the default scenes to out/ (PNG and EXR, with
# ray statistics), then benchmark, cross-check and write the report to out/report/.
# REPORT=full runs the full default set (SPD standard sizes, bunny, conference room, Cornell
# box) instead of the quick one; results already in out/report/results are reused (resume).
set -euo pipefail
exe=${1:?usage: main-job.sh PATH/TO/accelbench}
out=${OUT_DIR:-out}
mkdir -p "$out"
scenes=(
  "scenes/cornell-box.json cornell-box"
  "scenes/bunny.json bunny"
  "scenes/business-cards/heckbert_minray.nff heckbert"
  "scenes/business-cards/kensler_aek.nff kensler"
  "spd:balls:3 spd-balls-3"
)
for entry in "${scenes[@]}"; do
  read -r scene name <<<"$entry"
  echo "== render $scene"
  "$exe" render "$scene" --out "$out/$name.png" --stats "$out/$name.json"
  "$exe" render "$scene" --out "$out/$name.exr" --quiet
done
echo "main-job: images and statistics in $out/"

if [[ "${REPORT:-quick}" == full ]]; then
  "$exe" report --out "$out/report"
else
  "$exe" report --quick --out "$out/report"
fi
echo "main-job: report in $out/report/index.html and $out/report/report.md"
