#!/usr/bin/env bash
# Install, from Debian 12's packages, exactly the build and run dependencies that are missing.
# Idempotent: does nothing (and needs no network) when everything is installed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build git pkg-config
  libembree-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libglm-dev libtbb-dev
  libopenimageio-dev openimageio-tools libopencv-core-dev   # OIIO's CMake config needs the last two
  libbenchmark-dev libbenchmark-tools catch2 nlohmann-json3-dev libcli11-dev zlib1g-dev
  libtinygltf-dev                                           # glTF 2.0 scenes
  python3 python3-matplotlib python3-numpy python3-scipy    # the report; scipy: compare.py U test
  slurm-wlm munge                                           # tests/slurm: a local Slurm cluster
  chromium                                                  # tests: the report page, headless
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to apt-get install" >&2; exit 2; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
