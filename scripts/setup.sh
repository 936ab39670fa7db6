#!/usr/bin/env bash
# Installs hotbox's Debian packages (deps.txt), builds it, and runs the default case.
# Debian 12, as root (or with sudo available).
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
grep -v '^\s*#' deps.txt | grep -v '^\s*$' | xargs $SUDO apt-get install -y -q --no-install-recommends
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHOTBOX_MPI=ON
cmake --build build -j"$(nproc)"
./build/hotbox --version
./build/hotbox run cases/default.ini
