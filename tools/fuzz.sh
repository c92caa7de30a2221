#!/usr/bin/env bash
# Builds gwrl's libFuzzer targets (tests/fuzz/) with Debian's clang under AddressSanitizer
# and UBSan, replays the kept regression inputs, then fuzzes each target from its seed
# corpus: a bounded number of inputs (--runs N; ctest's fuzz_smoke) or for a time
# (--time SECONDS per target, default 60). Prints the inputs tried per target; exits 1
# on a crash (the input is left in BUILD/crashes/TARGET/), 77 when clang cannot fuzz.
#
#   tools/fuzz.sh                      # 60 s per target
#   tools/fuzz.sh --time 600 router    # one target, longer
#   tools/fuzz.sh --runs 2000          # what ctest runs
#   tools/fuzz.sh --build-only         # what ./test.sh runs before ctest
set -euo pipefail

src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$src/build/fuzz"
runs=""
build_only=0
seconds=60
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --time) seconds="$2"; shift 2 ;;
    --build-dir) build="$2"; shift 2 ;;
    --build-only) build_only=1; shift ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[[ ${#targets[@]} -gt 0 ]] || targets=(config checkpoint dataset store router)

if ! command -v clang++ >/dev/null; then
  echo "fuzz: no clang++ (apt-get install clang libclang-rt-14-dev); skipped"; exit 77
fi
# Every file this run writes outside $build (the link probe, each target's new corpus, the
# targets' own temporary files: TMPDIR) lies in one directory, removed on pass and fail.
scratch="$(mktemp -d /tmp/gwrl-fuzz.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT
probe="$scratch/probe"
mkdir "$probe"
echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' > "$probe/p.cpp"
if ! clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" 2>/dev/null; then
  echo "fuzz: clang++ cannot link -fsanitize=fuzzer (apt-get install libclang-rt-14-dev); skipped"
  exit 77
fi

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$src" -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only -fno-sanitize-recover=undefined" \
    -DCMAKE_C_FLAGS="-O1 -gline-tables-only" \
    -DGWRL_SANITIZE=ON -DGWRL_FUZZ=ON -DGWRL_BUILD_TESTS=OFF -DGWRL_NATIVE=OFF \
    "${launcher[@]}" >"$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
fi
jobs="${GWRL_FUZZ_JOBS:-2}"
nice -n 5 cmake --build "$build" --target fuzz_all -j"$jobs" >"$build.build.log" 2>&1 ||
  { tail -40 "$build.build.log"; exit 1; }
[[ $build_only -eq 0 ]] || { echo "fuzz: targets built in $build"; exit 0; }

export TMPDIR="$scratch"
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
summary=""
for t in "${targets[@]}"; do
  bin="$build/tests/fuzz/fuzz_$t"
  [[ -x "$bin" ]] || bin="$build/bin/fuzz_$t"
  seeds="$src/tests/fuzz/corpus/$t"
  regressions="$src/tests/fuzz/regressions/$t"
  crashes="$build/crashes/$t"
  mkdir -p "$crashes"
  work="$(mktemp -d "$scratch/corpus-$t.XXXXXX")"
  # Every input that ever crashed a target runs first, once each.
  if compgen -G "$regressions/*" >/dev/null; then
    if ! "$bin" "$regressions"/* >"$build/$t.regressions.log" 2>&1; then
      echo "fuzz_$t: a regression input crashes again:"; tail -30 "$build/$t.regressions.log"
      status=1
    fi
  fi
  limit=(-max_total_time="$seconds")
  # A bounded run (ctest's) explores from a fixed seed, so a test result is repeatable.
  [[ -n "$runs" ]] && limit=(-runs="$runs" -seed=1)
  log="$build/$t.log"
  if ! "$bin" "${limit[@]}" -timeout=10 -rss_limit_mb=2560 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$crashes/" "$work" "$seeds" >"$log" 2>&1; then
    echo "fuzz_$t: CRASH"; grep -E "ERROR|runtime error|SUMMARY|Test unit written" "$log" | head -20
    status=1
  fi
  done_runs="$(grep -oE 'stat::number_of_executed_units: [0-9]+' "$log" | grep -oE '[0-9]+$' || echo '?')"
  secs="$(grep -oE 'Done [0-9]+ runs in [0-9]+ second' "$log" | grep -oE 'in [0-9]+' | grep -oE '[0-9]+' || echo '?')"
  cov="$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | grep -oE '[0-9]+' || echo '?')"
  corpus="$(find "$work" -type f | wc -l)"
  summary+="$(printf '%-11s %9s inputs %5s s  cov %6s  new corpus %5s\n' "$t" "$done_runs" "$secs" "$cov" "$corpus")"$'\n'
  rm -rf "$work"
done
echo "fuzz: inputs tried per target (logs in $build/<target>.log)"
printf '%s' "$summary"
exit $status
