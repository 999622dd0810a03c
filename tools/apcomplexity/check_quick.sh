#!/usr/bin/env bash
# CTest "apcomplexity_quick": runs apcomplexity --quick into a fresh directory and checks that
# every CSV, plot and the exponent table exist and hold measured rows. apcomplexity itself
# exits non-zero when a required exponent could not be fitted.
set -euo pipefail
bin=$1 out=$2
rm -rf "$out"
"$bin" --quick --out "$out"
fail() { echo "apcomplexity_quick: $*" >&2; exit 1; }
for axis in states factors sizes period successors; do
  for f in "$axis.csv" "$axis-kernels.csv"; do
    [ -s "$out/$f" ] || fail "missing $f"
    [ "$(wc -l < "$out/$f")" -ge 3 ] || fail "$f has fewer than two data rows"
  done
  grep -q ',ap-pi/sweeps,ok,' "$out/$axis.csv" || fail "$axis.csv has no measured ap-pi/sweeps row"
  for p in time memory kernels; do
    png="$out/$axis-$p.png"
    [ -s "$png" ] || fail "missing $axis-$p.png"
    [ "$(head -c 4 "$png" | od -An -tx1 | tr -d ' \n')" = 89504e47 ] || fail "$axis-$p.png is not a PNG"
  done
done
for f in exponents.csv exponents.txt run.txt; do [ -s "$out/$f" ] || fail "missing $f"; done
# Every axis has a finite ap-pi/sweeps exponent, and the improvement axes both kernels'.
for axis in states factors sizes period successors; do
  grep -Eq "^$axis,ap-pi/sweeps,[0-9]+,-?[0-9]" "$out/exponents.csv" || fail "no ap-pi/sweeps exponent on $axis"
done
for axis in factors sizes; do
  for k in improve-factored improve-plain; do
    grep -Eq "^$axis,kernel:$k,[0-9]+,-?[0-9]" "$out/exponents.csv" || fail "no $k exponent on $axis"
  done
done
bad=$(awk -F, 'NR > 1 && $9 != 0 { print $1 "/" $2 }' "$out/exponents.csv")
[ -z "$bad" ] || fail "failed fits: $bad"
echo "apcomplexity_quick: all outputs present in $out"
