#!/usr/bin/env bash
# control/ is pure maths: Eigen and the C++ standard library only, no clock, no I/O, no DDS,
# no Bullet, no protobuf (docs/architecture.md, the folder stack). Checks every #include in control/
# against an allow-list, then builds control/ as a project of its own that finds Eigen alone.
# Usage: check_control_purity.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src=$1 work=$2
allowed_std='algorithm|array|cmath|cstddef|cstdint|limits|numbers|numeric|optional|span|sstream|stdexcept|string|type_traits|utility|variant|vector'
status=0
while IFS= read -r line; do
  header=$(sed -E 's/^[^#]*#include *[<"]([^>"]+)[>"].*/\1/' <<<"${line#*:*:}")
  if [[ $header =~ ^(Eigen/|unsupported/Eigen/|convoy/control/) ]] || [[ $header =~ ^($allowed_std)$ ]]; then
    continue
  fi
  echo "control/ must stay pure Eigen: forbidden include <$header> at ${line%%:#*}" >&2
  status=1
done < <(grep -rn '#include' "$src/control")
if grep -rnE 'std::chrono|std::cout|std::cerr|printf|fopen|std::thread|getenv' "$src/control"; then
  echo "control/ must not read a clock, do I/O or start threads (lines above)" >&2
  status=1
fi
((status == 0)) || exit 1
cmake -S "$src/tests/purity/standalone" -B "$work" -DCONVOY_SOURCE_DIR="$src" >/dev/null
cmake --build "$work" -j2 >/dev/null
echo "control/ is pure: allowed includes only, and it builds with Eigen alone"
