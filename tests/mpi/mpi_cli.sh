#!/usr/bin/env bash
# apsolve-mpi end to end under mpirun -n 1, 2, 3: the ap-solution/1 it writes against apsolve's on
# the shipped models and one generated model of every apgen family (objective and values within
# the sum of both certified bounds, same policy tables, same keys), a .fab read by range on
# each rank, bad input (exit 2, one message from rank 0, nothing written, a bad .fab row on
# rank 1 included) and interruption (exit 130, nothing written).
# Two parts, so that each ctest stays short: "agreement" and "errors".
set -u
bin="$1"; src="$2"; mpirun="$3"; part="$4"
. "$(dirname "${BASH_SOURCE[0]}")/../lib.sh"
mpi() { local n="$1"; shift; "$mpirun" -n "$n" --oversubscribe "$bin/apsolve-mpi" "$@"; }

# compare SERIAL DISTRIBUTED [policy]: same format and keys, numbers within the sum of the bounds,
# and (unless the third argument is "nopolicy") the same policy tables.
compare() {
  /usr/bin/python3 - "$1" "$2" "${3:-policy}" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
check_policy = sys.argv[3] != "nopolicy"
m = a["error_bound"] + b["error_bound"]
problems = []
if a["format"] != b["format"] or a["method"] != b["method"]: problems.append("format or method differs")
if set(a) - set(b) - {"threads"}: problems.append(f"keys missing: {sorted(set(a) - set(b))}")
if abs(a["objective"] - b["objective"]) > m: problems.append(f"objective {a['objective']} vs {b['objective']}, margin {m}")
if a["state_order"] != b["state_order"]: problems.append("state names differ")
worst = max(abs(a["values"][s] - b["values"][s]) for s in a["state_order"])
if a["values"].keys() != b["values"].keys() or worst > m: problems.append(f"values differ by {worst}, margin {m}")
if check_policy and a["policy"] != b["policy"]: problems.append("policy differs")
if not b["converged"]: problems.append("not converged")
print("; ".join(problems) if problems else f"ok: objective {b['objective']:.10g}, worst value gap {worst:.2g} <= {m:.2g}")
sys.exit(1 if problems else 0)
PY
}

if [ "$part" = agreement ]; then
"$bin/apgen" -q -o "$tmp/random.json" random --states 300 --sizes 2,3 --persistence 1,2 --successors 4 --seed 3 || bad "apgen random"
"$bin/apgen" -q -o "$tmp/portfolio.json" portfolio --persistence 1,3 || bad "apgen portfolio"
"$bin/apgen" -q -o "$tmp/traffic.cbor" traffic --rows 1 --cols 2 --persistence 2,3 || bad "apgen traffic"
"$bin/apgen" -q -o "$tmp/figure1.json" figure1 || bad "apgen figure1"
models=("$src/models/figure1.json" "$src/models/figure1-slippery.json" "$src/models/open-loop-trap.json"
        "$tmp/random.json" "$tmp/portfolio.json" "$tmp/traffic.cbor" "$tmp/figure1.json")
# Each mpirun costs about a second here, so the models take the rank counts and methods in turn
# (two each, every one on three or four models); tests/mpi/test_agreement.cpp covers every
# combination in-process. The distributed rows are summed in the same order as the serial ones,
# so sweeps and AP-VI give the same policy; BiCGStab (KSP against Eigen's) may settle ties
# differently, and is compared on values only.
specs=("2:" "3:--order rcm" "1:--method ap-vi" "3:--evaluation krylov")
k=0
for model in "${models[@]}"; do
  name=$(basename "$model")
  check "apsolve $name" 0 "$bin/apsolve" "$model" -q --threads 1 -o "$tmp/serial.json"
  check "apsolve $name ap-vi" 0 "$bin/apsolve" "$model" -q --threads 1 --method ap-vi -o "$tmp/serial-vi.json"
  for spec in "${specs[$((k % 4))]}" "${specs[$(((k + 1) % 4))]}"; do
    n=${spec%%:*}; opts=${spec#*:}
    # shellcheck disable=SC2086
    check "apsolve-mpi -n $n $name $opts" 0 mpi "$n" "$model" -q $opts -o "$tmp/dist.json"
    ref="$tmp/serial.json"; [ "$opts" = "--method ap-vi" ] && ref="$tmp/serial-vi.json"
    policy=policy; [ "$opts" = "--evaluation krylov" ] && policy=nopolicy
    if result=$(compare "$ref" "$tmp/dist.json" "$policy"); then ok; else bad "-n $n $name $opts: $result"; fi
  done
  k=$((k + 1))
done

# A .fab read by range on each rank: the same answer as apsolve on the same file.
"$bin/apsolve" convert "$tmp/random.json" "$tmp/random.fab" >/dev/null || bad "convert random"
"$bin/apsolve" convert "$tmp/traffic.cbor" "$tmp/traffic.fab" >/dev/null || bad "convert traffic"
for model in "$tmp/random.fab" "$tmp/traffic.fab"; do
  name=$(basename "$model")
  check "apsolve $name" 0 "$bin/apsolve" "$model" -q --threads 1 -o "$tmp/serial.json"
  for n in 1 2 3; do
    check "apsolve-mpi -n $n $name" 0 mpi "$n" "$model" -q -o "$tmp/dist.json"
    if result=$(compare "$tmp/serial.json" "$tmp/dist.json"); then ok; else bad "-n $n $name: $result"; fi
  done
  # --order rcm: rank 0 orders the whole model, every rank reads its renumbered states by range.
  check "apsolve-mpi -n 3 $name --order rcm" 0 mpi 3 "$model" -q --order rcm -o "$tmp/dist.json"
  if result=$(compare "$tmp/serial.json" "$tmp/dist.json"); then ok; else bad "-n 3 $name --order rcm: $result"; fi
done
check "summary fab" 0 mpi 2 "$tmp/random.fab"
grep -q "^sizes       300 states, 6 joint actions, 1800 (s,a) pairs, 7200 transition entries" "$tmp/out" && ok || bad "summary of a range-read .fab"

# State-dependent choices: about a quarter of random.json's pairs made unavailable ("next":
# null; every state keeps [0,0]; in every fifth state a2=1 is gone, so phase 1 releases a held
# a2=1 there), as a .fab of version 2 whose available section every rank reads for its range.
# The same answer as apsolve on the same file, the same policy (released entries included).
/usr/bin/python3 - "$tmp/random.json" "$tmp/masked.json" <<'PY' || bad "write the masked model"
import json, sys
doc = json.load(open(sys.argv[1]))
for rule in doc["transitions"]:
    a1, a2 = rule["action"]
    s = int(rule["state"])
    if [a1, a2] != [0, 0] and ((s % 5 == 1 and a2 == 1) or (s * 7 + a1 * 3 + a2) % 4 == 1):
        rule["next"] = None
        rule.pop("reward", None)
doc["name"] = "random-masked"
json.dump(doc, open(sys.argv[2], "w"))
PY
"$bin/apsolve" convert "$tmp/masked.json" "$tmp/masked.fab" >/dev/null || bad "convert masked"
for model in "$tmp/masked.json" "$tmp/masked.fab"; do
  name=$(basename "$model")
  check "apsolve $name" 0 "$bin/apsolve" "$model" -q --threads 1 -o "$tmp/serial.json"
  for spec in "1:" "2:--order rcm" "3:" "3:--method ap-vi"; do
    n=${spec%%:*}; opts=${spec#*:}
    ref="$tmp/serial.json"
    if [ "$opts" = "--method ap-vi" ]; then
      check "apsolve $name ap-vi" 0 "$bin/apsolve" "$model" -q --threads 1 --method ap-vi -o "$tmp/serial-vi.json"
      ref="$tmp/serial-vi.json"
    fi
    # shellcheck disable=SC2086
    check "apsolve-mpi -n $n $name $opts" 0 mpi "$n" "$model" -q $opts -o "$tmp/dist.json"
    if result=$(compare "$ref" "$tmp/dist.json"); then ok; else bad "-n $n $name $opts: $result"; fi
  done
done

# The summary: the same lines as apsolve's plus the exchange figures.
check "summary" 0 mpi 2 "$src/models/figure1.json"
grep -q "objective   14.70183781" "$tmp/out" && ok || bad "summary objective"
grep -q "2 rank(s)" "$tmp/out" && ok || bad "summary ranks"
grep -q "ghost fraction 0.0625" "$tmp/out" && ok || bad "summary ghost fraction"
[ "$(grep -c "^objective" "$tmp/out")" -eq 1 ] && ok || bad "only rank 0 prints"
fi

if [ "$part" = errors ]; then
"$bin/apgen" -q -o "$tmp/random.json" random --states 300 --sizes 2,3 --persistence 1,2 --successors 4 --seed 3 || bad "apgen random"

# Bad input: exit 2 on every rank, one message with the pointer, nothing written.
printf '{"format": "fa-mdp/1", "discount": 1.5, "states": 2, "factors": [{"values": 2}], "transitions": []}' > "$tmp/bad.json"
for n in 1 3; do
  check "bad discount -n $n" 2 mpi "$n" "$tmp/bad.json" -o "$tmp/never.json"
  [ "$(grep -c "at /discount" "$tmp/err")" -eq 1 ] && ok || { bad "one message naming the pointer (-n $n)"; cat "$tmp/err"; }
  [ ! -e "$tmp/never.json" ] && ok || bad "output written on bad input"
done
# A bad row in rank 1's range of a .fab (5 states, one a rank: rank 1 owns rows 4-7): every
# rank exits 2, the one message names the pointer and is printed by rank 0 ([1,0] with
# --tag-output). A damaged array is named by rank 0's whole-array pass.
bm="$src/tests/bad-models"
for spec in "5:binary-duplicate-successor.fab:rank 1: .*at /rows/6/entries/1: successor" \
            "3:binary-array-checksum.fab:rank 0: .*at /sections/value/checksum: checksum mismatch" \
            "2:binary-probability-sum.fab:rank 0: .*at /rows/3: the probabilities sum to"; do
  n=${spec%%:*}; rest=${spec#*:}; file=${rest%%:*}; want=${rest#*:}
  check "bad $file -n $n" 2 "$mpirun" -n "$n" --oversubscribe --tag-output "$bin/apsolve-mpi" "$bm/$file" -o "$tmp/never.json"
  [ "$(grep -c "error:" "$tmp/err")" -eq 1 ] && grep -q "^\[1,0\]<stderr>:error: $want" "$tmp/err" && ok ||
    { bad "$file -n $n: one message from rank 0 naming the pointer"; cat "$tmp/err"; }
  [ ! -e "$tmp/never.json" ] && ok || bad "output written on a bad slice"
done
check "missing model" 2 mpi 2 "$tmp/nope.json"
check "unknown option" 2 mpi 2 "$src/models/figure1.json" --no-such-option
check "direct refused" 2 mpi 2 "$src/models/figure1.json" --evaluation direct
check "memory limit per rank" 2 mpi 2 "$tmp/random.json" --memory-limit 4K -o "$tmp/never.json"
[ ! -e "$tmp/never.json" ] && ok || bad "output written over the memory limit"
# A .fab range is checked against the limit before it is read (the names fit in 40 KiB).
"$bin/apsolve" convert "$tmp/random.json" "$tmp/random.fab" >/dev/null || bad "convert random"
check "memory limit per rank, .fab range" 2 mpi 2 "$tmp/random.fab" --memory-limit 40K -o "$tmp/never.json"
grep -q "^error: rank 0: reading 150 states from state 0 of .*random.fab would need" "$tmp/err" && ok || { bad "range over the limit"; cat "$tmp/err"; }
[ ! -e "$tmp/never.json" ] && ok || bad "output written over the memory limit (.fab)"
check "iteration cap" 1 mpi 2 "$src/models/figure1.json" -q --max-iterations 1 -o "$tmp/capped.json"
grep -q '"converged": false' "$tmp/capped.json" && ok || bad "capped run reported"

# SIGINT to the last rank of mpirun job $1 once its stderr file $2 shows $3 and that rank has
# its handler; the job's exit status lands in $got.
interrupt_last_rank() {
  wait_text "$1" "$2" "$3"
  local rank; rank=$(pgrep -P "$1" -f apsolve-mpi | tail -1)
  wait_caught "$rank" 2; kill -INT "$rank" 2>/dev/null
  wait "$1"; got=$?
}

# SIGINT to one rank stops every rank: exit 130, nothing written. The model
# (tests/endless_model.py) cannot be solved to 1e-6 in hours on any machine, and the cap is
# lifted. The signal goes once rank 0 shows the progress line (the cycles are running on every
# rank) and the last rank has its handler (/proc), never after a sleep.
python3 "$src/tests/endless_model.py" "$tmp/slow.json"
: >"$tmp/err"
"$mpirun" -n 2 --oversubscribe "$bin/apsolve-mpi" "$tmp/slow.json" --method ap-vi --tolerance 1e-6 \
  --max-iterations 1000000000000000 --progress -o "$tmp/never.json" >"$tmp/out" 2>"$tmp/err" &
interrupt_last_rank $! "$tmp/err" "ap-vi: iteration "
contains "SIGINT: progress shown" "$tmp/err" "ap-vi: iteration [0-9]* sweeps"
[ "$got" -eq 130 ] && ok || { bad "SIGINT: exit $got, expected 130"; cat "$tmp/err"; }
[ ! -e "$tmp/never.json" ] && ok || bad "output written after SIGINT"

# SIGINT during an unbounded property check (issue 30), on 1 and 2 ranks: 130, the message,
# no output, no temporary. Pmin of reaching the goal from a, which leaves for the goal or the
# sink with probability 1e-15 each a step: policy iteration does not certify it (5e14 expected
# steps, beyond the 2^48 doubles resolve), and interval iteration narrows by 1 - 2e-15 a sweep,
# so 1e-6 takes some 1e16 sweeps (days), and the cap is lifted. The signal goes once rank 0
# shows the progress line (the sweeps are running on every rank) and the rank has its handler.
printf '%s' '{"format": "fa-mdp/1", "name": "leak", "states": ["a", "goal", "sink"],
  "factors": [{"name": "x", "values": 2, "persistence": 2}], "labels": {"goal": ["goal"]},
  "transitions": [{"state": "a", "action": "*", "next": {"a": 0.999999999999998, "goal": 1e-15, "sink": 1e-15}, "reward": 0},
                  {"state": "goal", "action": "*", "next": {"goal": 1}, "reward": 0},
                  {"state": "sink", "action": "*", "next": {"sink": 1}, "reward": 0}]}' >"$tmp/leak.json"
for n in 1 2; do
  : >"$tmp/err"
  "$mpirun" -n "$n" --oversubscribe "$bin/apsolve-mpi" "$tmp/leak.json" --property 'Pmin=? [ F "goal" ]' --tolerance 1e-6 \
    --max-iterations 1000000000000000 --progress -o "$tmp/interrupted-pmin.json" >"$tmp/out" 2>"$tmp/err" &
  interrupt_last_rank $! "$tmp/err" "interval iteration: iteration "
  [ "$got" -eq 130 ] && ok || { bad "property SIGINT -n $n: exit $got, expected 130"; cat "$tmp/err"; }
  contains "property SIGINT -n $n message" "$tmp/err" "interrupted by SIGINT: stopped cleanly, nothing written"
  if ls -a "$tmp" | grep -q interrupted; then bad "property SIGINT -n $n left $(ls -a "$tmp" | grep interrupted)"; else ok; fi
done
fi

finish "mpi_cli $part"
