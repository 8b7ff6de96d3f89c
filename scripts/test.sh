#!/usr/bin/env bash
# scripts/test.sh: set up (scripts/setup.sh), build, and run every test with ctest.
#
#   scripts/test.sh [ctest args...]     e.g. scripts/test.sh -L quick   or   -R env
#
# Exit status is ctest's: non-zero if any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --slurm
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
