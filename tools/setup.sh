#!/usr/bin/env bash
# Installs fedrl's build and run dependencies from Debian 12's archive (idempotent: installs only
# what is missing). Needs root (or sudo). Usage: tools/setup.sh [EXTRA_PACKAGE]... (the cluster
# tests name theirs: slurm-wlm munge, parallel).
set -euo pipefail
packages=(build-essential cmake pkg-config libeigen3-dev libsimgrid-dev libboost-dev
          libboost-program-options-dev libfmt-dev nlohmann-json3-dev doctest-dev
          libtomlplusplus-dev libmimalloc-dev python3-matplotlib python3-numpy clang-16 libc++-16-dev
          libc++abi-16-dev python3-dev pybind11-dev python3-pytest python3-pandas "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "fedrl setup: installing ${missing[*]}" >&2
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
