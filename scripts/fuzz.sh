#!/usr/bin/env bash
# libFuzzer targets of amflow's input readers (fuzz/, docs/reliability.md).
#
#   scripts/fuzz.sh build                  configure and build build-fuzz (clang)
#   scripts/fuzz.sh list                   the targets
#   scripts/fuzz.sh run TARGET SECONDS [libFuzzer args...]
#                                          fuzz one target (resumes its corpus)
#   scripts/fuzz.sh all SECONDS            every target in turn, SECONDS each
#   scripts/fuzz.sh merge [TARGET]         minimise the grown corpus into fuzz/corpus
#   scripts/fuzz.sh seeds                  rewrite fuzz/corpus's binary seeds
#   scripts/fuzz.sh replay [TARGET]        run every corpus and regression input once
#   scripts/fuzz.sh ci                     build, then every target for
#                                          AMFLOW_FUZZ_CI_SECONDS (15) s; nonzero on a crash
#                                          (AMFLOW_FUZZ_CI_REPLAY_ONLY: targets
#                                          only replayed)
#
# The corpus grows in $AMFLOW_FUZZ_WORK/corpus/TARGET (default build-fuzz/work)
# across runs: a second `run` continues where the first stopped, so the
# hour per target can be done in slices. fuzz/corpus/TARGET (the committed
# seeds) and fuzz/regressions/TARGET (inputs that once crashed) are read too,
# never written (except by `merge`). Crashes, leaks, timeouts and
# out-of-memory inputs land in $AMFLOW_FUZZ_WORK/crashes/TARGET/.
# Each run ends with a line: execs, exec/s, coverage, wall and cpu seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD_DIR=${AMFLOW_FUZZ_BUILD_DIR:-build-fuzz}
WORK=${AMFLOW_FUZZ_WORK:-$BUILD_DIR/work}
JOBS=${AMFLOW_JOBS:-$(nproc)}
# Leaks inside Debian's uninstrumented libraries are not ours (fuzz/lsan.supp);
# UB prints its stack.
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/fuzz/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
TARGETS=(fuzz_pipeline fuzz_cpuinfo fuzz_compare_files fuzz_cloud fuzz_demos fuzz_policy_config
  fuzz_checkpoint fuzz_umi)

# Per-target libFuzzer options. Checkpoints and demo files are binary
# containers of a few KB: allow inputs that long. libhdf5 and libtorch
# malloc sizes read from the file (4 GB seen) before they check them; the
# RSS limit still catches memory really used (docs/reliability.md).
target_args() {
  case "$1" in
    fuzz_pipeline) echo "-dict=$ROOT/fuzz/dict/pipeline.dict -max_len=8192" ;;
    fuzz_policy_config) echo "-dict=$ROOT/fuzz/dict/policy_config.dict" ;;
    fuzz_compare_files) echo "-dict=$ROOT/fuzz/dict/compare.dict" ;;
    fuzz_demos | fuzz_checkpoint | fuzz_umi) echo "-max_len=65536 -malloc_limit_mb=8192" ;;
    *) echo "" ;;
  esac
}

# Per-target time limit of one input, s. fuzz_demos: read_demos gives
# libhdf5 60 s in its child process before it kills it and reports the file
# as corrupt, then reads again in process what the child read: a corrupt
# variable-length string that kept libhdf5's global heap reader looping for
# almost the child's 60 s under ASan took 120 s in all. libFuzzer waits
# longer than that, to see the clean end rather than call it a timeout.
target_timeout() {
  case "$1" in
    fuzz_demos) echo "${AMFLOW_FUZZ_TIMEOUT:-150}" ;;
    # read_cloud kills its PCL child after 60 s: wait longer, for the clean end.
    fuzz_cloud) echo "${AMFLOW_FUZZ_TIMEOUT:-90}" ;;
    *) echo "${AMFLOW_FUZZ_TIMEOUT:-20}" ;;
  esac
}
# Per-target sanitizer options. fuzz_demos: libhdf5 asks for 4 GB for a
# corrupt 26 KB file (hdf5_4gb_malloc_untouched.hdf5); ASan would map the
# chunk and its 512 MB of shadow, which every later fork of read_demos' child
# check then copies (20 execs/s instead of 40). Refusing allocations over 2 GB
# (malloc returns NULL, libhdf5 fails cleanly) is what a machine without
# overcommit does too.
target_asan() {
  case "$1" in
    fuzz_demos) echo "${ASAN_OPTIONS:-allocator_may_return_null=1:max_allocation_size_mb=2048}" ;;
    *) echo "${ASAN_OPTIONS:-}" ;;
  esac
}

build() {
  local start=$(date +%s)
  # Not NDEBUG: assertions are checks the fuzzer should reach. -O1 as
  # libFuzzer's documentation advises for sanitizers.
  cmake -S . -B "$BUILD_DIR" -G Ninja -DAMFLOW_FUZZ=ON \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=Fuzz -DCMAKE_CXX_FLAGS_FUZZ="-O1 -g" -DCMAKE_C_FLAGS_FUZZ="-O1 -g" >/dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS" --target fuzzers fuzz_make_seeds
  echo "fuzz build: $(($(date +%s) - start)) s"
}

known() {
  local t
  for t in "${TARGETS[@]}"; do [ "$t" = "$1" ] && return 0; done
  echo "fuzz.sh: no target '$1'; targets: ${TARGETS[*]}" >&2
  exit 2
}

# fuzz_cloud needs PCL (plugins/pcl_io); a build without it has no such
# binary: skipped (true), not a failure.
skip_without_pcl() {
  if [ "$1" = fuzz_cloud ] && [ ! -x "$BUILD_DIR/bin/fuzz_cloud" ] &&
    ! grep -q '^PCL_DIR:PATH=/' "$BUILD_DIR/CMakeCache.txt" 2>/dev/null; then
    echo "fuzz.sh: fuzz_cloud skipped (built without PCL: apt install libpcl-dev)"
    return 0
  fi
  return 1
}

# run TARGET SECONDS [args]: returns libFuzzer's exit status (0: no crash).
run() {
  local t=$1 secs=$2
  shift 2
  known "$t"
  local corpus=$WORK/corpus/$t crashes=$WORK/crashes/$t log=$WORK/logs/$t.log
  mkdir -p "$corpus" "$crashes" "$WORK/logs" "fuzz/corpus/$t" "fuzz/regressions/$t"
  local bin=$BUILD_DIR/bin/$t
  skip_without_pcl "$t" && return 0
  [ -x "$bin" ] || { echo "fuzz.sh: $bin not built (scripts/fuzz.sh build)" >&2; exit 2; }
  local rc=0 t0 t1 cpu0 cpu1
  touch "$WORK/logs/$t.start"
  t0=$(date +%s.%N)
  cpu0=$(children_cpu)
  # shellcheck disable=SC2046
  ASAN_OPTIONS=$(target_asan "$t") "$bin" $(target_args "$t") -max_total_time="$secs" -timeout="$(target_timeout "$t")" \
    -rss_limit_mb=${AMFLOW_FUZZ_RSS_MB:-2048} -print_final_stats=1 \
    -artifact_prefix="$crashes/" "$@" \
    "$corpus" "fuzz/corpus/$t" "fuzz/regressions/$t" >"$log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  cpu1=$(children_cpu)
  summary "$t" "$log" "$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b - a}')" "$(awk -v a="$cpu0" -v b="$cpu1" 'BEGIN{print b - a}')" "$rc"
  return $rc
}

# User + system seconds of this shell's finished children.
children_cpu() {
  local tck
  tck=$(getconf CLK_TCK)
  awk -v tck="$tck" '{print ($16 + $17) / tck}' /proc/$$/stat
}

summary() {
  local t=$1 log=$2 wall=$3 cpu=$4 rc=$5
  local execs eps cov ft corp
  execs=$(awk '/stat::number_of_executed_units/{print $2}' "$log" | tail -1)
  eps=$(awk '/stat::average_exec_per_sec/{print $2}' "$log" | tail -1)
  cov=$(grep -oE '^#[0-9]+.*cov: [0-9]+' "$log" | tail -1 | grep -oE 'cov: [0-9]+' | awk '{print $2}')
  ft=$(grep -oE 'ft: [0-9]+' "$log" | tail -1 | awk '{print $2}')
  corp=$(ls "$WORK/corpus/$t" | wc -l)
  printf '%-20s rc %s  execs %s  exec/s %s  cov %s  ft %s  corpus %s  wall %.0f s  cpu %.0f s\n' \
    "$t" "$rc" "${execs:-?}" "${eps:-?}" "${cov:-?}" "${ft:-?}" "$corp" "$wall" "$cpu"
  if [ "$rc" -ne 0 ]; then
    echo "  crash/timeout/oom: see $log; the input:" >&2
    find "$WORK/crashes/$t" -type f -newer "$WORK/logs/$t.start" >&2 || true
    grep -m3 -E 'ERROR: |SUMMARY: |runtime error' "$log" >&2 || true
  fi
}

merge() {
  local t=$1
  known "$t"
  mkdir -p "fuzz/corpus/$t" "$WORK/corpus/$t"
  local before after
  before=$(ls "fuzz/corpus/$t" | wc -l)
  # shellcheck disable=SC2046
  ASAN_OPTIONS=$(target_asan "$t") "$BUILD_DIR/bin/$t" $(target_args "$t") -merge=1 "fuzz/corpus/$t" "$WORK/corpus/$t" \
    >"$WORK/logs/$t.merge.log" 2>&1
  after=$(ls "fuzz/corpus/$t" | wc -l)
  echo "$t: fuzz/corpus/$t $before -> $after files ($(du -sh "fuzz/corpus/$t" | cut -f1))"
}

replay() {
  local t=$1
  known "$t"
  skip_without_pcl "$t" && return 0
  local files=()
  mapfile -t files < <(find "fuzz/corpus/$t" "fuzz/regressions/$t" -type f 2>/dev/null)
  [ ${#files[@]} -gt 0 ] || return 0
  # shellcheck disable=SC2046
  ASAN_OPTIONS=$(target_asan "$t") "$BUILD_DIR/bin/$t" $(target_args "$t") -runs=1 "${files[@]}" >"$WORK/logs/$t.replay.log" 2>&1
  echo "$t: ${#files[@]} inputs replayed"
}

# The text seeds: the shipped and test pipelines (alone, and with the file
# they include as part 2), a pipeline split over an include with a variant
# and --set strings, the training config, a cpuinfo, a comparison's files.
text_seeds() {
  local c=fuzz/corpus f
  mkdir -p $c/fuzz_pipeline $c/fuzz_policy_config $c/fuzz_cpuinfo $c/fuzz_compare_files
  for f in pipelines/*.yaml pipelines/examples/*.yaml tests/pipelines/*.yaml; do
    if grep -q 'common/base.yaml' "$f"; then
      { cat "$f"; printf '#----\n#----\n'; cat tests/pipelines/common/base.yaml; } \
        >"$c/fuzz_pipeline/$(basename "$f")"
    else
      cp "$f" "$c/fuzz_pipeline/$(basename "$f")"
    fi
  done
  {
    printf 'include: [inc.yaml]\nvars: { ctrl_rate: 100, kp: 60 }\nnodes:\n  pid:\n    params: { kp: ${kp} }\n'
    printf 'variants:\n  soft: { nodes.pid.params.kd: 4.0, vars.kp: 15 }\n#----\n'
    sed '/^variants:/,$d' pipelines/examples/pid_mass.yaml
    printf '#----\n#----\nsoft\nnodes.pid.params.ki=3\nclock.duration=2\n'
    printf 'nodes.metrics=null\nrecord=[plant.position]\n'
  } >$c/fuzz_pipeline/split_include_variant_sets.yaml
  { printf '\001'; cat plugins/policy_diffusion/configs/handheld_indoor.yaml; } \
    >$c/fuzz_policy_config/handheld_indoor_train.yaml
  printf 'processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 pni avx avx2 fma\n\nprocessor\t: 1\n' \
    >$c/fuzz_cpuinfo/x86.txt
  printf 'processor\t: 0\nBogoMIPS\t: 50.00\nFeatures\t: fp asimd sve\n' >$c/fuzz_cpuinfo/arm.txt
  cat >$c/fuzz_compare_files/plan_and_status.json <<'JSON'
{
  "format": "amflow comparison",
  "format_version": 1,
  "amflow": {"version": "0.1.0", "commit": "unknown"},
  "pipeline": "/p/peg.yaml",
  "name": "peg",
  "sets": ["clock.duration=2"],
  "variants": [
    {"name": "a", "pipeline_variant": "", "sets": [], "resolved": "ab12"},
    {"name": "b", "pipeline_variant": "ik", "sets": ["x=1"], "resolved": "cd34"}
  ],
  "first_seed": 1,
  "seeds": 3
}
#----
{"exit_status": 0, "timed_out": false, "seconds": 1.5, "executor": "local", "lost": ""}
JSON
}

cmd=${1:-}
shift || true
case "$cmd" in
  build) build ;;
  list) printf '%s\n' "${TARGETS[@]}" ;;
  run)
    [ $# -ge 2 ] || { echo "usage: fuzz.sh run TARGET SECONDS [libFuzzer args]" >&2; exit 2; }
    run "$@"
    ;;
  all)
    [ $# -ge 1 ] || { echo "usage: fuzz.sh all SECONDS" >&2; exit 2; }
    fail=0
    for t in "${TARGETS[@]}"; do run "$t" "$1" || fail=1; done
    exit $fail
    ;;
  merge)
    if [ $# -ge 1 ]; then merge "$1"; else for t in "${TARGETS[@]}"; do merge "$t"; done; fi
    ;;
  replay)
    mkdir -p "$WORK/logs"
    if [ $# -ge 1 ]; then replay "$1"; else for t in "${TARGETS[@]}"; do replay "$t"; done; fi
    ;;
  seeds)
    "$BUILD_DIR/bin/fuzz_make_seeds" fuzz/corpus
    text_seeds
    ;;
  ci)
    build
    mkdir -p "$WORK/logs"
    fail=0
    for t in "${TARGETS[@]}"; do
      # AMFLOW_FUZZ_CI_REPLAY_ONLY: targets to replay instead of fuzz (a
      # crash that is open and found again within seconds); none today.
      case " ${AMFLOW_FUZZ_CI_REPLAY_ONLY-} " in
        *" $t "*) replay "$t" || fail=1 ;;
        *) run "$t" "${AMFLOW_FUZZ_CI_SECONDS:-15}" || fail=1 ;;
      esac
    done
    exit $fail
    ;;
  *)
    sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'
    [ -z "$cmd" ] && exit 0
    exit 2
    ;;
esac
