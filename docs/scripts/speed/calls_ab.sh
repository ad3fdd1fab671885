#!/bin/bash
# Whole runs of this checkout against a copy of it with a patch applied, alternately: a
# temporary worktree of HEAD with PATCH applied, each on its own compile cache (the copy's
# compiled first), then ROUNDS rounds of best_calls.py (best of three 1,000-step calls of B1
# and B2, us a step) on each thread count, this checkout (A) then the copy (B):
#   BED=<bench cache>/bed_15000.h5 docs/scripts/speed/calls_ab.sh PATCH ROUNDS "1 2"
set -e
patch=$(realpath "$1"); rounds=$2; threads=$3
here=$(git rev-parse --show-toplevel); script="$here/docs/scripts/speed/best_calls.py"
copy=$(mktemp -d); trap 'git -C "$here" worktree remove --force "$copy"' EXIT
git -C "$here" worktree add --detach --force "$copy" HEAD > /dev/null
git -C "$copy" apply "$patch"
py="$here/.venv/bin/python"
run() { NUMBA_CACHE_DIR="$1/.numba_cache" PYTHONPATH="$1" "$py" "$script" "$2" "$3"; }
run "$copy" 1 compile > /dev/null
for _ in $(seq "$rounds"); do
  for t in $threads; do run "$here" "$t" A; run "$copy" "$t" B; done
done
