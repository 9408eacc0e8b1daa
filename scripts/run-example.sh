#!/usr/bin/env bash
# Sets up, builds marionette and runs the main example.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc 2>/dev/null || echo 2)"
# Every example must pass the checker; the main example (the reference paper's hose case) is run
# end to end: the motion goes to build/hose_assembly.json, the joint loads to build/hose_assembly.csv.
./build/runtime/marionette check examples/*.task
./build/runtime/marionette run examples/hose_assembly.task --json build/hose_assembly.json --csv build/hose_assembly.csv
