#!/usr/bin/env bash
# Installs, with apt-get, the Debian 12 packages cefm builds and tests with. Idempotent: when
# everything is present it only checks and returns.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libtbb-dev libeigen3-dev libembree-dev libcgal-dev libgmp-dev libmpfr-dev
  libboost-graph-dev libtinygltf-dev libcli11-dev nlohmann-json3-dev libfmt-dev libstb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # Data: CGAL's example meshes (the demo's default input) and assimp's test models.
  libcgal-demo assimp-testmodels
)
if [ "${CEFM_WITH_NODE:-0}" = 1 ]; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
