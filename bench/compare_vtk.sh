#!/usr/bin/env bash
# Sets up VTK 9.7.2 in a virtual environment under target/ and runs bench/compare_vtk.py.
# Not part of CI. Offscreen rendering on a machine without a display goes through EGL; on
# Debian that needs `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (run as root).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/vtk-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet vtk==9.7.2 numpy
fi
cargo build --release
exec "$venv/bin/python" bench/compare_vtk.py "$@"
