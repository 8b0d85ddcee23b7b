#!/usr/bin/env bash
# Sets up Mitsuba 3 (3.9.1) in a virtual environment under target/ and runs
# bench/compare_mitsuba.py: volray's path tracer against Mitsuba's scalar_rgb variant on
# bench/box.toml and bench/dense.toml. Not part of CI.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/mitsuba-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet mitsuba==3.9.1 numpy
fi
cargo build --release
exec "$venv/bin/python" bench/compare_mitsuba.py "$@"
