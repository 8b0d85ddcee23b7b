#!/usr/bin/env bash
# Sort-last scaling on the machine it runs on: a scene (by default bench/mlobb-1024.toml, 1 GiB
# of voxels; bench/mlobb-1024-iso.toml is its isosurface) rendered by
# `mpirun -np N volray render` for N = 1, 2, 4, 8, each rank with its share of the cores, and
# by one process without MPI. Usage: bench/sort_last_scaling.sh [SCENE]. Prints each run's report (frame time, per-rank render and
# compositing time, bytes exchanged, peak memory). Ranks are not bound to cores: Open MPI binds
# one or two ranks to a core each, which would leave the threads of `-np 1` one core. Needs the
# binary built with `cargo build --release --features mpi` and Open MPI's mpirun.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/volray
scene=${1:-bench/mlobb-1024.toml}
data=bench/data/mlobb_1024.nrrd
if [ ! -f "$data" ]; then
  mkdir -p bench/data
  "$bin" generate marschner-lobb --size 1024 -o "$data"
fi
cores=$(nproc)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
echo "== one process, $cores threads"
"$bin" render "$scene" -o "$out/one.png" --threads "$cores"
for n in 1 2 4 8; do
  threads=$(( cores / n > 0 ? cores / n : 1 ))
  echo "== mpirun -np $n, $threads thread(s) a rank"
  mpirun --oversubscribe --bind-to none -np "$n" "$bin" render "$scene" -o "$out/ranks-$n.png" \
    --threads "$threads"
done
