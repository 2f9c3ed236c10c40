#!/usr/bin/env bash
# ThreadSanitizer check of the thread-safety rule (README "Thread safety"): builds only the
# thread tests (tests/test_threads.cpp, target landsight_thread_tests) and what they link with
# -fsanitize=thread (preset `tsan`), then runs them; the first data race stops the run with a
# report and a non-zero exit. scripts/tsan.supp silences reports inside third-party libraries
# only (each line says why); none covers landsight's own code.
# Extra CMake arguments may be given in LANDSIGHT_CMAKE_ARGS (CI turns warnings into errors).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
# shellcheck disable=SC2086
cmake --preset tsan ${LANDSIGHT_CMAKE_ARGS:-} >/dev/null
cmake --build --preset tsan
echo "tsan: built in $((SECONDS - start)) s"
# Reports go to files, then to the log: the tests decode frames with stderr silenced (codec
# libraries print their own diagnostics), and a report printed then would be lost.
reports=build-tsan/tsan-report
rm -f "$reports".*
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/scripts/tsan.supp log_path=$PWD/$reports ${TSAN_OPTIONS:-}"
status=0
build-tsan/tests/landsight_thread_tests --gtest_brief=1 || status=$?
if compgen -G "$reports.*" >/dev/null; then
  cat "$reports".*
  [ "$status" -ne 0 ] || status=1
fi
echo "tsan: done in $((SECONDS - start)) s (exit $status)"
exit "$status"
