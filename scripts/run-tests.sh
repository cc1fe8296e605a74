#!/bin/sh
# Runs each cmocka test binary, prints its output and a closing summary line.
# Tests find the tool as $SHIFTLAB (the binary just built).
set -u
SHIFTLAB="$(pwd)/${BIN:-shiftlab}"
export SHIFTLAB
export SHIFTLAB_SHARED="${SHIFTLAB_SHARED:-$(cd .. && pwd)/shared}"
pass=0; fail=0; failed=""
for t in "$@"; do
    if "$t"; then pass=$((pass+1)); else fail=$((fail+1)); failed="$failed $(basename "$t")"; fi
done
echo
[ -n "$failed" ] && echo "failed suites:$failed"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
