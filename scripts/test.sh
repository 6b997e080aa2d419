#!/usr/bin/env bash
# The project's test command (README, .ci/run): installs the Debian packages, builds the
# `default` preset (RelWithDebInfo, warnings as errors) and runs every CTest test. (.ci/run
# also builds the `release` preset.)
# Extra arguments go to ctest, e.g. `scripts/test.sh -L classifier`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)
cmake --preset default
cmake --build --preset default -j "$jobs"
ctest --preset default -j "$jobs" "$@"
