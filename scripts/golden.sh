#!/bin/sh
# golden.sh -- regenerate the golden baselines under tests/golden/run/ from the
# current build (`make golden`). Runs tests/data/golden.ini with `shiftlab run`
# and, when the build can draw them, adds its figures with `shiftlab plot`.
# tests/test_compare.c then compares a fresh run against this directory with
# `shiftlab compare`'s default tolerances. Review the diff (git diff --stat
# tests/golden) and commit it together with the change that moved the curves.
#
#   sh scripts/golden.sh            # uses ./shiftlab (or $SHIFTLAB)
#
# The new baseline is written next to the old one and swapped in only when
# complete, so an interrupted run never leaves a half-written golden.
set -eu
BIN="${SHIFTLAB:-./shiftlab}"
SCEN=tests/data/golden.ini
DEST=tests/golden/run
TMP="tests/golden/.run.tmp.$$"
LIMIT_KB=500

[ -x "$BIN" ] || { echo "golden.sh: $BIN not found: build it first (make all)" >&2; exit 2; }
[ -f "$SCEN" ] || { echo "golden.sh: $SCEN missing" >&2; exit 2; }
mkdir -p tests/golden
rm -rf "$TMP"
trap 'rm -rf "$TMP"' EXIT INT TERM

"$BIN" run "$SCEN" -o "$TMP" --quiet
if "$BIN" plot "$TMP" --quiet >/dev/null 2>&1 && ls "$TMP"/figures/*.png >/dev/null 2>&1; then
    # keep the PNGs only (the compared files); SVGs are not golden data
    rm -f "$TMP"/figures/*.svg "$TMP"/figures/*.pdf
    echo "golden.sh: figures: $(ls "$TMP"/figures/*.png | wc -l) PNG" >&2
else
    rm -rf "$TMP/figures"
    echo "golden.sh: figures skipped (shiftlab plot is not available in this build)" >&2
fi
rm -rf "$TMP/animation" "$TMP/index.html"

kb=$(du -sk "$TMP" | cut -f1)
if [ "$kb" -gt "$LIMIT_KB" ]; then
    echo "golden.sh: $kb KB is over the $LIMIT_KB KB budget: coarsen sim.output_dt or the figures in $SCEN" >&2
    exit 1
fi

rm -rf "$DEST.old"
[ -d "$DEST" ] && mv "$DEST" "$DEST.old"
mv "$TMP" "$DEST"
rm -rf "$DEST.old"
trap - EXIT INT TERM
echo "golden.sh: wrote $DEST ($kb KB) from $("$BIN" --version)" >&2
