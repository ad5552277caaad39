#!/usr/bin/env bash
# The test command: install, build, run every test (GoogleTest through ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cd build
ctest --output-on-failure --no-tests=error -j"$(nproc)" --timeout 600
