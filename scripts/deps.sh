#!/usr/bin/env bash
# Installs SensorCL's build and run dependencies from Debian packages, only
# what is missing, so a fresh machine needs nothing by hand. Arguments name
# further packages (the sanitizer and fuzzing scripts add clang's).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  ocl-icd-opencl-dev opencl-clhpp-headers opencl-c-headers pocl-opencl-icd clinfo
  libeigen3-dev libopenmesh-dev libopenexr-dev libgeographiclib-dev doctest-dev
  libembree-dev libpng-dev libjpeg62-turbo-dev libzstd-dev gnuplot-nox
  nlohmann-json3-dev libcli11-dev libassimp-dev
  openmpi-bin libopenmpi-dev
  "$@"
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
