#!/usr/bin/env bash
# A downstream CMake project against the installed convoy: `cmake --install` of the build into
# a scratch prefix, then tests/packaging/consumer configured with only that prefix
# (find_package(convoy)), built, and run (it checks the formation geometry it computes with
# convoy::control). Usage: consumer_test.sh BUILD_DIR CONSUMER_SOURCE_DIR
set -euo pipefail
build=$1
consumer=$2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
prefix=$scratch/prefix

run() {  # runs a step, shows its output only when it fails
  local what=$1
  shift
  if ! "$@" >"$scratch/step.log" 2>&1; then
    echo "FAIL: $what: $*" >&2
    tail -40 "$scratch/step.log" >&2
    exit 1
  fi
}
run "cmake --install" cmake --install "$build" --prefix "$prefix"
for f in lib/cmake/convoy/convoyConfig.cmake lib/cmake/convoy/convoyConfigVersion.cmake \
         lib/cmake/convoy/convoyTargets.cmake lib/libconvoy_control.a \
         include/convoy/control/formation.hpp share/convoy/dds/convoy_profiles.xml \
         share/convoy/scenarios/paper-sim.pbtxt etc/convoy/robot.pbtxt \
         lib/systemd/system/convoy-agent@.service bin/convoy bin/convoy-agent; do
  [[ -e $prefix/$f ]] || { echo "FAIL: the install has no $f" >&2; exit 1; }
done
run "configure the consumer" cmake -S "$consumer" -B "$scratch/build" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
found=$(sed -n 's/^convoy_DIR:PATH=//p' "$scratch/build/CMakeCache.txt")
[[ $found == "$prefix/lib/cmake/convoy" ]] || {
  echo "FAIL: find_package(convoy) found '$found', expected $prefix/lib/cmake/convoy" >&2
  exit 1
}
run "build the consumer" cmake --build "$scratch/build"
if ! out=$("$scratch/build/convoy_consumer" 2>&1); then
  echo "FAIL: convoy_consumer: $out" >&2
  exit 1
fi
echo "consumer: $out"
