#!/usr/bin/env bash
# Installs apsolve's build and test dependencies from Debian 12's packages. Idempotent: when
# everything is present it changes nothing; otherwise it runs apt-get update, then install.
set -euo pipefail
packages=(
  build-essential cmake
  libeigen3-dev libsuitesparse-dev libboost-graph-dev nlohmann-json3-dev libfmt-dev zlib1g-dev
  doctest-dev libcli11-dev libbenchmark-dev gnuplot-nox
  clang-14 libclang-rt-14-dev libomp-14-dev graphviz
  libtorch-dev libopenblas0-openmp libmujoco-dev
  libgl-dev libegl-dev libglu1-mesa-dev libopengl-dev libglx-dev
  sumo sumo-tools
  petsc-dev libopenmpi-dev openmpi-bin pkg-config
  python3 pybind11-dev python3-dev python3-numpy python3-scipy python3-pytest python3-matplotlib
  git python3-venv python3-pip python3-build python3-wheel python3-setuptools  # pip install .
  chromium chromium-driver python3-selenium  # tests/report_browser.py
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup: installed ${#missing[@]} packages in $SECONDS s"
