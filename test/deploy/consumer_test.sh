#!/usr/bin/env bash
# deploy.consumer: installs the `development` component of BUILD_DIR into a temporary prefix,
# then configures, builds and runs test/deploy/consumer (find_package(teleassist), links
# teleassist::classifier_service) against it: the package config, its dependencies, the
# headers and the static libraries must be enough for another project.
# Usage: consumer_test.sh CMAKE BUILD_DIR SOURCE_DIR
set -euo pipefail
cmake_cmd=$1
build=$2
source=$3

work=$(mktemp -d "${TMPDIR:-/tmp}/teleassist-consumer.XXXXXX")
trap 'rm -rf "$work"' EXIT
run() {  # run LOG COMMAND...: quiet unless it fails
  local log=$1
  shift
  "$@" > "$work/$log" 2>&1 || { cat "$work/$log"; echo "FAIL: $*"; exit 1; }
}
run install.log "$cmake_cmd" --install "$build" --prefix "$work/prefix" --component development
[[ -f $work/prefix/lib/cmake/teleassist/teleassistConfig.cmake ]] ||
  { echo "FAIL: no lib/cmake/teleassist/teleassistConfig.cmake in the prefix"; exit 1; }
[[ ! -e $work/prefix/bin ]] || { echo "FAIL: the development component installed programs"; exit 1; }
run configure.log "$cmake_cmd" -S "$source/test/deploy/consumer" -B "$work/build" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix"
run build.log "$cmake_cmd" --build "$work/build"
"$work/build/classify_symbols" "$source/config/models/hard_drive.yaml"
echo "deploy.consumer: find_package(teleassist) + teleassist::classifier_service built and ran"
