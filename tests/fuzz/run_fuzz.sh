#!/usr/bin/env bash
# Builds and runs convoy's libFuzzer targets (tests/fuzz/README.md) in a clang tree of its own,
# BUILD/fuzz (BUILD: the main build directory), configured with -DCONVOY_FUZZ=ON.
#
#   run_fuzz.sh [--build-dir BUILD] [all]          build, then fuzz and regress every target
#   run_fuzz.sh [--build-dir BUILD] build          configure (once) and build the clang tree
#   run_fuzz.sh [--build-dir BUILD] run TARGET...  build, fuzz TARGET, then run its regressions
#   run_fuzz.sh [--build-dir BUILD] regress TARGET...  only its committed corpus and regressions
#   run_fuzz.sh [--build-dir BUILD] seeds          rewrite the committed seeds of fuzz_record
#                                                  (BUILD/bin/convoy sim) and fuzz_dds_samples
# Targets: fuzz_scenario fuzz_record fuzz_dds_samples.
#
# Fuzzing a target runs it for CONVOY_FUZZ_SECONDS (default 45) with -timeout=10 and
# -rss_limit_mb=2048 (CONVOY_FUZZ_FLAGS adds libFuzzer flags, e.g. "-fork=2 -ignore_crashes=1").
# New inputs go to a fresh corpus in the build tree (BUILD/fuzz/work/TARGET/corpus, first on
# the command line), never into the source tree; the committed seeds come second. Crash, leak,
# timeout and OOM reproducers land in BUILD/fuzz/work/TARGET/artifacts/. Any of them makes this
# script exit non-zero and print the reproducer; a reproducer kept as a regression input goes to
# tests/fuzz/regressions/TARGET/, which every run replays.
set -euo pipefail

fuzz_source_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=$(cd "$fuzz_source_dir/../.." && pwd)
build_dir=$source_dir/build
targets=(fuzz_scenario fuzz_record fuzz_dds_samples)
seconds=${CONVOY_FUZZ_SECONDS:-45}
jobs=${CONVOY_FUZZ_JOBS:-$(nproc)}
read -r -a extra_flags <<<"${CONVOY_FUZZ_FLAGS:-}"
common_flags=(-timeout=10 -rss_limit_mb=2048)
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
if [[ -z ${ASAN_SYMBOLIZER_PATH:-} ]] && command -v llvm-symbolizer-19 >/dev/null; then
  export ASAN_SYMBOLIZER_PATH=$(command -v llvm-symbolizer-19)  # readable crash stacks
fi

die() {
  echo "run_fuzz.sh: $*" >&2
  exit 1
}

if [[ ${1:-} == --build-dir ]]; then
  [[ $# -ge 2 ]] || die "--build-dir needs a directory"
  build_dir=$(cd "$2" && pwd)
  shift 2
fi
fuzz_dir=$build_dir/fuzz
command=${1:-all}
[[ $# -gt 0 ]] && shift

is_target() {
  local target
  for target in "${targets[@]}"; do [[ $1 == "$target" ]] && return 0; done
  return 1
}

# The clang++ of the fuzz tree: CONVOY_FUZZ_CXX, else clang++-19 or a clang++ of version 17 or
# later (clang 14 to 16 lack C++20's aggregate deduction that the code uses).
find_clang() {
  local candidate version
  for candidate in ${CONVOY_FUZZ_CXX:-clang++-19 clang++}; do
    command -v "$candidate" >/dev/null || continue
    version=$("$candidate" -dumpversion)
    if [[ -n ${CONVOY_FUZZ_CXX:-} || ${version%%.*} -ge 17 ]]; then
      command -v "$candidate"
      return 0
    fi
  done
  die "no clang++ 17 or later (clang++-19): install the packages of deploy/packages.txt" \
    "(deploy/setup), or name one in CONVOY_FUZZ_CXX"
}

build_tree() {
  local cxx
  cxx=$(find_clang) || exit 1
  if ! grep -qs "^CMAKE_CXX_COMPILER:[A-Z]*=$cxx\$" "$fuzz_dir/CMakeCache.txt"; then
    rm -rf "$fuzz_dir/CMakeCache.txt" "$fuzz_dir/CMakeFiles"  # new, or another compiler
    local generator=()
    command -v ninja >/dev/null && generator=(-G Ninja)
    # -O1 -g without NDEBUG: fast enough to fuzz, asserts on, readable stacks.
    cmake -S "$source_dir" -B "$fuzz_dir" "${generator[@]}" \
      -DCMAKE_CXX_COMPILER="$cxx" -DCONVOY_FUZZ=ON \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g" >/dev/null
  fi
  cmake --build "$fuzz_dir" --parallel "$jobs" --target "${targets[@]}" "$@"
}

# The read-only seed directories of a target, after its committed corpus.
seed_dirs() {
  local target=$1 dir
  [[ -d $fuzz_source_dir/corpus/$target ]] && echo "$fuzz_source_dir/corpus/$target"
  case $target in
    fuzz_scenario)
      echo "$source_dir/deploy/scenarios"
      echo "$source_dir/deploy/robots"  # the robot config files the same harness parses
      for dir in "$source_dir"/tests/*/scenarios; do [[ -d $dir ]] && echo "$dir"; done
      ;;
  esac
}

# A libFuzzer dictionary of scenario.proto's field and enum value names.
write_scenario_dict() {
  local proto=$source_dir/idl/scenario/scenario.proto
  {
    sed -nE 's/^[[:space:]]*(optional[[:space:]]+|repeated[[:space:]]+)?[A-Za-z_][A-Za-z0-9_.]*[[:space:]]+([a-z_][a-z0-9_]*)[[:space:]]*=[[:space:]]*[0-9]+.*/"\2"/p' "$proto"
    sed -nE 's/^[[:space:]]*([A-Z][A-Z0-9_]*)[[:space:]]*=[[:space:]]*[0-9]+[[:space:]]*;.*/"\1"/p' "$proto"
    printf '%s\n' '" {"' '"}"' '": "' '"\x0A"' '"#"' '"-"' '"inf"' '"nan"' '"1e308"' '"true"' '"0x"'
  } | sort -u >"$1"
}

# Prints the reproducers written since `stamp`, and how to replay and keep them.
report_artifacts() {
  local target=$1 stamp=$2 artifact found=0
  while IFS= read -r artifact; do
    found=1
    echo "run_fuzz.sh: $target: reproducer $artifact"
    echo "  replay: $fuzz_dir/bin/$target $artifact"
    echo "  keep:   cp $artifact $fuzz_source_dir/regressions/$target/"
  done < <(find "$fuzz_dir/work/$target/artifacts" -type f -newer "$stamp" 2>/dev/null)
  [[ $found -eq 1 ]] || echo "run_fuzz.sh: $target: no reproducer written (see the log above)"
}

fuzz_target() {
  local target=$1 work=$fuzz_dir/work/$1
  local binary=$fuzz_dir/bin/$target
  rm -rf "$work/corpus"
  mkdir -p "$work/corpus" "$work/artifacts"
  local seeds=() dict=() seed
  while IFS= read -r seed; do seeds+=("$seed"); done < <(seed_dirs "$target")
  if [[ $target == fuzz_scenario ]]; then
    write_scenario_dict "$work/scenario.dict"
    dict=("-dict=$work/scenario.dict")
  fi
  local stamp=$work/started
  touch "$stamp"
  echo "run_fuzz.sh: $target: fuzzing for ${seconds} s (corpus $work/corpus, seeds ${seeds[*]})"
  local status=0
  "$binary" -max_total_time="$seconds" "${common_flags[@]}" -print_final_stats=1 \
    -artifact_prefix="$work/artifacts/" "${dict[@]}" "${extra_flags[@]}" \
    "$work/corpus" "${seeds[@]}" >"$work/fuzz.log" 2>&1 || status=$?
  if [[ $status -ne 0 ]]; then
    tail -n 150 "$work/fuzz.log"
    echo "run_fuzz.sh: $target: FAILED (exit $status; whole log $work/fuzz.log)"
    report_artifacts "$target" "$stamp"
    return 1
  fi
  grep -E '^#[0-9]+[[:space:]]+(INITED|DONE)|^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' \
    "$work/fuzz.log" || true
  echo "run_fuzz.sh: $target: passed ($(find "$work/corpus" -type f | wc -l) new corpus inputs)"
}

# Replays the kept crash reproducers (and with --corpus the committed seeds), one run each so
# that every failing input is named: each must pass.
regress_target() {
  local target=$1 with_corpus=${2:-} inputs=() input failing=()
  local dirs=("$fuzz_source_dir/regressions/$target")
  [[ -n $with_corpus ]] && dirs+=("$fuzz_source_dir/corpus/$target")
  while IFS= read -r input; do inputs+=("$input"); done < <(
    find "${dirs[@]}" -type f ! -name 'README*' 2>/dev/null | sort)
  if [[ ${#inputs[@]} -eq 0 ]]; then
    echo "run_fuzz.sh: $target: no regression inputs"
    return 0
  fi
  local log=$fuzz_dir/work/$target/regress.log
  mkdir -p "$(dirname "$log")"
  : >"$log"
  for input in "${inputs[@]}"; do
    if ! "$fuzz_dir/bin/$target" "${common_flags[@]}" "$input" >"$log.one" 2>&1; then
      failing+=("$input")
      grep -E 'runtime error|ERROR: |what\(\)|fuzz check failed|SUMMARY' "$log.one" | head -n 6
    fi
    cat "$log.one" >>"$log"
  done
  rm -f "$log.one"
  if [[ ${#failing[@]} -gt 0 ]]; then
    printf "run_fuzz.sh: $target: regression input FAILED: %s\n" "${failing[@]}"
    echo "run_fuzz.sh: $target: ${#failing[@]} of ${#inputs[@]} regression inputs fail (log $log)"
    return 1
  fi
  echo "run_fuzz.sh: $target: ${#inputs[@]} regression inputs pass"
}

# Small run records from `convoy sim` (the main build) of shortened shipped scenarios, and
# damaged copies: cut inside an entry, cut inside the header entry, a flipped payload byte,
# the bare magic, a wrong magic.
write_record_seeds() {
  local convoy=$build_dir/bin/convoy out=$fuzz_source_dir/corpus/fuzz_record
  [[ -x $convoy ]] || die "$convoy not built (the main build makes it)"
  local tmp
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"; trap - RETURN' RETURN
  sed -E 's/^duration_s: .*/duration_s: 0.05/' \
    "$source_dir/deploy/scenarios/exp1-circle.pbtxt" >"$tmp/circle.pbtxt"
  sed -E -e 's/^duration_s: .*/duration_s: 0.2/' -e 's/at_s: 20 /at_s: 0.05 /' \
    -e 's/at_s: 40 /at_s: 0.1 /' \
    "$source_dir/deploy/scenarios/convoy-10-loss.pbtxt" >"$tmp/loss.pbtxt"
  sed -E 's/^duration_s: [0-9.]+/duration_s: 0.03/' \
    "$source_dir/deploy/scenarios/paper-sim-sm.pbtxt" >"$tmp/sliding.pbtxt"
  mkdir -p "$out"
  local name
  for name in circle loss sliding; do
    "$convoy" sim -q --no-csv --out "$tmp/$name" "$tmp/$name.pbtxt" >/dev/null
    cp "$tmp/$name/run.record" "$out/$name.record"
  done
  local full=$out/circle.record size
  size=$(stat -c %s "$full")
  head -c $((size - 7)) "$full" >"$out/circle-cut-tail.record"
  head -c 40 "$full" >"$out/circle-cut-header.record"
  cp "$full" "$out/circle-bad-crc.record"
  printf '\xff' | dd of="$out/circle-bad-crc.record" bs=1 seek=30 conv=notrunc status=none
  printf 'CONVOYREC1\n' >"$out/magic-only.record"
  printf 'CONVOYREC2\n\x01\x00\x00\x00' >"$out/bad-magic.record"
  echo "run_fuzz.sh: record seeds in $out:"
  ls -l "$out"
}

case $command in
  build)
    build_tree
    ;;
  run | regress)
    [[ $# -gt 0 ]] || die "$command needs a target: ${targets[*]}"
    for target in "$@"; do is_target "$target" || die "unknown target $target"; done
    build_tree
    failed=0
    for target in "$@"; do
      if [[ $command == run ]]; then
        fuzz_target "$target" || failed=1
        regress_target "$target" || failed=1
      else
        regress_target "$target" --corpus || failed=1
      fi
    done
    exit $failed
    ;;
  all)
    build_tree
    failed=0
    for target in "${targets[@]}"; do
      fuzz_target "$target" || failed=1
      regress_target "$target" || failed=1
    done
    exit $failed
    ;;
  seeds)
    build_tree fuzz_dds_seed_writer
    "$fuzz_dir/bin/fuzz_dds_seed_writer" "$fuzz_source_dir/corpus/fuzz_dds_samples"
    write_record_seeds
    ;;
  *)
    die "unknown command $command (all, build, run, regress, seeds)"
    ;;
esac
