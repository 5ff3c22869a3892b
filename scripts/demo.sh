#!/usr/bin/env bash
# Installs what is missing, builds, and segments a default mesh (CGAL's cactus, from Debian's
# libcgal-demo), writing its outputs to out/. Pass another mesh as the first argument.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
out=$root/out
mkdir -p "$out"
input=${1:-}
if [ -z "$input" ]; then
  input=$out/cactus.off
  if [ ! -f "$input" ]; then
    tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -O data/meshes/cactus.off > "$input.tmp"
    mv "$input.tmp" "$input"
  fi
fi
stem=$(basename "${input%.*}")
"$root/build/cefm" info "$input"
"$root/build/cefm" segment "$input" -o "$out/$stem.seg" --json > "$out/$stem.json"
"$root/build/cefm" segment "$input" -o "$out/$stem.ply"
echo "demo: wrote $out/$stem.seg, $out/$stem.ply and $out/$stem.json"
