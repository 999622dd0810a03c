#!/usr/bin/env bash
# Robustness where it is newest (issue 36; docs/reliability.md, "Robustness"): a .fab cut short
# while it is read, simulations under signals and their bound and verdict, memory limits on
# endless input, caps and progress of the baselines, invalid UTF-8 in CBOR/MessagePack, and
# the messages of the size and number options. Everything runs in a scratch directory;
# signals go only to processes this script started. No check depends on the machine's
# speed: a race is accepted either way it falls, and a signal is sent once the process has
# its handler (/proc/PID/status) or has shown progress.
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
m="$src/models/figure1.json"
"$bin/apsolve" "$m" -q -o "$tmp/fig-sol.json" || bad "reference solve"

# 1. A .fab truncated while apsolve reads it: exit 0 with the complete output (the cut came
# after the read) or exit 2 naming the change (or the truncation, when it came first), never a
# signal, and no output on failure. The converted .fab is byte for byte the original.
"$bin/apgen" random --states 40000 --sizes 2,3 --persistence 1,2 --successors 8 --seed 3 \
  -o "$tmp/big.fab" >/dev/null 2>&1 || bad "apgen big.fab"
size=$(stat -c %s "$tmp/big.fab")
for d in 0 0.005 0.02 0.05 0.1 0.2 0.4 0.8; do
  cp "$tmp/big.fab" "$tmp/t.fab"; rm -f "$tmp/t-out.fab"
  "$bin/apsolve" convert "$tmp/t.fab" "$tmp/t-out.fab" >/dev/null 2>"$tmp/err" & pid=$!
  sleep "$d"; truncate -s $((size / 2)) "$tmp/t.fab"; wait "$pid"; got=$?
  case "$got" in
    0) cmp -s "$tmp/t-out.fab" "$tmp/big.fab" && ok || bad "truncation after $d s: exit 0 with a different output" ;;
    2) if grep -q "changed while it was read\|truncated" "$tmp/err"; then ok; else bad "truncation after $d s: $(cat "$tmp/err")"; fi
       [ ! -e "$tmp/t-out.fab" ] && ok || bad "truncation after $d s: output written" ;;
    *) bad "truncation after $d s: exit $got $(head -c 300 "$tmp/err")" ;;
  esac
done
ls -A "$tmp" | grep -q apsolve-tmp && bad "a temporary left behind" || ok

# 2. simulate: SIGTERM and SIGINT stop it (143, 130) wherever they land; the run itself would
# take minutes (10^10 steps, the bound). episodes x horizon past the bound is refused.
for sig in TERM INT; do
  "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" --episodes 1000000 --horizon 10000 \
    >"$tmp/out" 2>"$tmp/err" & pid=$!
  wait_caught "$pid" "$(kill -l "$sig")"; kill -"$sig" "$pid"; wait "$pid"; got=$?
  want=$((128 + $(kill -l "$sig")))
  [ "$got" -eq "$want" ] && ok || bad "simulate SIG$sig: exit $got, expected $want"
  contains "simulate SIG$sig reported" "$tmp/err" "interrupted by SIG$sig"
done
check "simulate horizon 2^64-1" 2 "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" --horizon 18446744073709551615
contains "simulate bound named" "$tmp/err" "steps a simulation may take"
check "simulate 10^5 x 10^5 + 1" 2 "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" --episodes 100000 --horizon 100001
check "simulate -q" 0 "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" -q --episodes 10 --horizon 50
[ ! -s "$tmp/out" ] && ok || bad "simulate -q printed $(cat "$tmp/out")"
# A 10-step horizon leaves most of the return out: the verdict must not be "inside".
check "simulate short horizon" 0 "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" --horizon 10
grep -q "inside the 95% interval" "$tmp/out" && bad "a 10-step horizon called inside: $(cat "$tmp/out")" || ok
contains "short horizon verdict" "$tmp/out" "agreement   \(inconclusive\|disagrees\)"
check "simulate long horizon" 0 "$bin/apsolve" simulate "$m" "$tmp/fig-sol.json" --horizon 1000 --episodes 200
contains "long horizon agrees" "$tmp/out" "agreement   exact objective inside the 95% interval"

# 3. Memory limits: endless whitespace or one endless string on stdin or a FIFO stops at the
# limit (a stream has no size: "a stream of JSON").
yes ' ' | "$bin/apsolve" - -q --memory-limit 50M >/dev/null 2>"$tmp/err"; got=$?
[ "$got" -eq 2 ] && ok || bad "endless whitespace on stdin: exit $got"
contains "endless whitespace stopped" "$tmp/err" "a stream of JSON; stopped after"
{ printf '{"name": "'; yes x | tr -d '\n'; } | "$bin/apsolve" - -q --memory-limit 50M >/dev/null 2>"$tmp/err"; got=$?
[ "$got" -eq 2 ] && ok || bad "endless string on stdin: exit $got"
contains "endless string stopped" "$tmp/err" "in one token"
mkfifo "$tmp/endless.json"
yes ' ' >"$tmp/endless.json" 2>/dev/null & writer=$!
check "endless FIFO" 2 "$bin/apsolve" "$tmp/endless.json" -q --memory-limit 50M
kill "$writer" 2>/dev/null; wait "$writer" 2>/dev/null
grep -q " 0 B of" "$tmp/err" && bad "a FIFO described as 0 B: $(cat "$tmp/err")" || ok
# A document held whole (a solution) over the limit is refused from its size, unread; a model
# is streamed (its text may be larger than its arrays) and counted as it is built.
truncate -s 60M "$tmp/sparse.json"
check "solution over the limit" 2 "$bin/apsolve" evaluate "$m" "$tmp/sparse.json" -q --memory-limit 50M
contains "refused from its size" "$tmp/err" "reading $tmp/sparse.json (60.00 MiB on disk)"

# A stream that outgrows the limit is described as a stream, not as "0 B of JSON".
{ printf '{"name": "x", "states": ['; yes '"s", ' | head -c 20000000; printf '"s"]}'; } |
  "$bin/apsolve" - -q --memory-limit 2M >/dev/null 2>"$tmp/err"; got=$?
[ "$got" -eq 2 ] && ok || bad "growing document on stdin: exit $got"
contains "stdin described as a stream" "$tmp/err" "parsing <stdin> (a stream of JSON"
# --evaluation krylov counts its linear system beside the model before building it (the same
# figure auto computes); --dot counts the graph beside the model. Neither writes anything.
"$bin/apgen" random --states 5000 --sizes 2,3 --persistence 1,2 --successors 8 --seed 3 \
  -o "$tmp/mid.fab" >/dev/null 2>&1 || bad "apgen mid.fab"
check "krylov over the limit" 2 "$bin/apsolve" "$tmp/mid.fab" -q --evaluation krylov --memory-limit 12M -o "$tmp/k.json"
contains "krylov refused" "$tmp/err" "the Krylov evaluation (its linear system, the model and the value tables) would need"
[ ! -e "$tmp/k.json" ] && ok || bad "krylov over the limit wrote its output"
check "krylov within the limit" 0 "$bin/apsolve" "$tmp/mid.fab" -q --evaluation krylov --memory-limit 64M
check "dot over the limit" 2 "$bin/apsolve" "$tmp/mid.fab" -q --evaluation sweeps --memory-limit 30M --dot "$tmp/g.dot"
contains "dot refused" "$tmp/err" "the policy's graph (--dot) beside the model would need"
ls "$tmp"/g.dot* >/dev/null 2>&1 && bad "dot over the limit wrote a file" || ok

# 4. The baselines honour --max-iterations and --max-sweeps and say which cap stopped them
# (exit 1); stationary's search counts evaluations. --progress shows a line for a baseline
# and for --compare; the run is then stopped (it would take minutes).
"$bin/apgen" random --states 30 --sizes 2,3 --persistence 1,2 --successors 3 --seed 5 \
  -o "$tmp/small.json" >/dev/null 2>&1 || bad "apgen small.json"
check "stationary --max-iterations 5" 1 "$bin/apsolve" "$tmp/small.json" --method stationary --max-iterations 5 -o "$tmp/st.json"
contains "stationary iteration cap" "$tmp/out" "status      iteration limit reached after 5 iteration(s)"
contains "stationary evaluations" "$tmp/st.json" '"evaluations": 5'
check "stationary --max-sweeps 40" 1 "$bin/apsolve" "$tmp/small.json" --method stationary --max-sweeps 40
contains "stationary sweep cap" "$tmp/out" "status      evaluation sweep limit reached"
for method in naive augmented augmented-history exhaustive; do
  check "$method --max-iterations 1" 1 "$bin/apsolve" "$tmp/small.json" --method "$method" --max-iterations 1
  contains "$method iteration cap" "$tmp/out" "status      iteration limit reached after 1 iteration(s)"
done
"$bin/apgen" random --states 3000 --sizes 2,3 --persistence 1,2 --successors 3 --seed 5 \
  -o "$tmp/st3k.fab" >/dev/null 2>&1 || bad "apgen st3k.fab"
for run in "--method stationary" "--compare"; do
  # Emptied here, not only by the child's redirection: a wait that read the previous run's
  # text would signal the new process before its handler exists.
  : >"$tmp/err"
  # shellcheck disable=SC2086
  "$bin/apsolve" "$tmp/st3k.fab" $run --progress >/dev/null 2>"$tmp/err" & pid=$!
  wait_text "$pid" "$tmp/err" ": iteration "; wait_caught "$pid" 15; kill -TERM "$pid"; wait "$pid"; got=$?
  [ "$got" -eq 143 ] && ok || bad "$run --progress: exit $got"
  contains "$run shows progress" "$tmp/err" ": iteration [0-9]* sweeps"
done

# 5. Invalid UTF-8 in a CBOR or MessagePack string: exit 2 at its pointer, nothing written
# (JSON's lexer refuses it itself).
"$bin/apsolve" convert "$m" "$tmp/f.cbor" >/dev/null && "$bin/apsolve" convert "$m" "$tmp/f.msgpack" >/dev/null ||
  bad "convert figure1"
python3 - "$tmp" <<'PY' || bad "making the invalid UTF-8 files"
import sys
d = sys.argv[1]
for ext, head in (("cbor", b"\x62"), ("msgpack", b"\xa2")):  # a 2-byte string: "s1", the second state
    b = open(f"{d}/f.{ext}", "rb").read()
    i = b.index(head + b"s1")
    open(f"{d}/bad.{ext}", "wb").write(b[:i] + head + b"s\xff" + b[i + 3:])
PY
for ext in cbor msgpack; do
  check "invalid UTF-8 in $ext" 2 "$bin/apsolve" "$tmp/bad.$ext" -q -o "$tmp/u.json"
  contains "invalid UTF-8 in $ext named" "$tmp/err" "bad.$ext: at /states/1: the string is not valid UTF-8 (byte 0xFF"
  [ ! -e "$tmp/u.json" ] && ok || bad "invalid UTF-8 in $ext: output written"
  check "convert invalid UTF-8 in $ext" 2 "$bin/apsolve" convert "$tmp/bad.$ext" "$tmp/u.msgpack"
  [ ! -e "$tmp/u.msgpack" ] && ok || bad "convert of invalid UTF-8 in $ext wrote"
done

# 6. Messages: a subnormal tolerance is a positive finite number; an overflowing size is too
# large, zero is not positive, and each names its option.
"$bin/apsolve" "$m" -q --tolerance 1e-320 --max-iterations 3 >/dev/null 2>"$tmp/err"; got=$?
[ "$got" -ne 2 ] && ok || bad "--tolerance 1e-320 refused: $(cat "$tmp/err")"
check "--memory-limit 99999999999999999999T" 2 "$bin/apsolve" "$m" -q --memory-limit 99999999999999999999T
contains "overflowing size" "$tmp/err" "\-\-memory-limit: '99999999999999999999T' is too large"
check "--memory-limit 0" 2 "$bin/apsolve" "$m" -q --memory-limit 0
contains "zero size" "$tmp/err" "\-\-memory-limit: must be a positive size"
check "apgen --memory-limit 1e400" 2 "$bin/apgen" figure1 -o "$tmp/g.json" --memory-limit 1e400
contains "apgen overflowing size" "$tmp/err" "is too large"

finish robustness
