#!/usr/bin/env bash
# Installs every Debian 12 package windworn's build, tests and demo need: ffmpeg for the demo's
# turntable.mp4, Slurm and munge for the one-node cluster of the Slurm test
# (scripts/slurm-local.sh; the packages' own services are not needed and may stay stopped).
# Idempotent and non-interactive: packages already present are skipped.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  pocl-opencl-icd ocl-icd-opencl-dev opencl-c-headers opencl-clhpp-headers clinfo
  libopenmesh-dev libcgal-dev libcgal-demo libeigen3-dev libgmp-dev libmpfr-dev libboost-dev
  libosmesa6-dev libegl-dev libgl-dev libgles-dev mesa-common-dev
  libopenimageio-dev openimageio-tools libopenexr-dev
  libglm-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libfmt-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  ffmpeg
  slurmctld slurmd slurm-client munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present" >&2
  exit 0
fi

echo "setup: installing ${#missing[@]} packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
