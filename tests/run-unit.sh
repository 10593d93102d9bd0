#!/bin/sh
# Runs every cmocka unit-test binary given, prints each one's report and a total line, and exits
# non-zero if any test failed.
passed=0
failed=0
for t in "$@"; do
    out=$(ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 "$t" 2>&1)
    rc=$?
    printf '%s\n' "$out"
    p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | tail -1)
    f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | tail -1)
    passed=$((passed + ${p:-0}))
    if [ $rc -ne 0 ]; then
        failed=$((failed + ${f:-1}))
    fi
done
echo "unit: $passed passed, $failed failed"
[ $failed -eq 0 ]
