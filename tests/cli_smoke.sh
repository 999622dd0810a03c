#!/usr/bin/env bash
# End-to-end checks of the command-line tools: exit statuses, outputs, nothing written on failure.
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

check "solve figure1" 0 "$bin/apsolve" "$src/models/figure1.json"
contains "objective printed" "$tmp/out" "objective   14.7018378"
check "solve figure1 to a file" 0 "$bin/apsolve" "$src/models/figure1.json" -q -o "$tmp/sol one.json"
contains "solution format" "$tmp/sol one.json" '"format": "ap-solution/1"'
check "solve to stdout" 0 "$bin/apsolve" "$src/models/figure1.json" --method ap-vi -o -
contains "stdout is the JSON" "$tmp/out" '"method": "ap-vi"'
for ev in sweeps direct krylov; do
  check "evaluation $ev" 0 "$bin/apsolve" "$src/models/figure1.json" --evaluation "$ev"
  contains "objective $ev" "$tmp/out" "objective   14.7018378"
done
check "evaluate stored policy" 0 "$bin/apsolve" evaluate "$src/models/figure1.json" "$tmp/sol one.json"
contains "evaluate value" "$tmp/out" "objective   14.7018378"
check "simulate stored policy" 0 "$bin/apsolve" simulate "$src/models/figure1.json" "$tmp/sol one.json" --episodes 50 --horizon 600
contains "simulate agrees" "$tmp/out" "inside the 95% interval"
# A property's solution: simulate runs its step rules (F<=6: exactly 6 steps) and agrees.
check "property solution" 0 "$bin/apsolve" "$src/models/figure1.json" --property 'Pmax=? [ F<=6 "goal" ]' -q -o "$tmp/prop6.json"
check "simulate property" 0 "$bin/apsolve" simulate "$src/models/figure1.json" "$tmp/prop6.json" --episodes 50
contains "simulate property steps" "$tmp/out" "episodes    50 x 6 steps (the step bound)"
contains "simulate property estimate" "$tmp/out" "simulated   1.000000 +- 0.000000"
contains "simulate property agrees" "$tmp/out" "agreement   exact value inside the 95% interval"
sed 's/"layout": "step-state-fixed"/"layout": "state-step"/' "$tmp/prop6.json" > "$tmp/prop6-bad.json"
check "simulate property: a broken step policy" 2 "$bin/apsolve" simulate "$src/models/figure1.json" "$tmp/prop6-bad.json"
contains "broken step policy names the pointer" "$tmp/err" "at /step_policy: expected"
check "iteration cap" 1 "$bin/apsolve" "$src/models/figure1.json" --max-iterations 1 -o "$tmp/capped.json"
contains "capped is reported" "$tmp/capped.json" '"converged": false'

printf '{"format": "fa-mdp/1", "discount": 1.5, "states": 2, "factors": [{"values": 2}], "transitions": []}' > "$tmp/bad.json"
check "bad discount" 2 "$bin/apsolve" "$tmp/bad.json" -o "$tmp/never.json"
contains "bad discount names the pointer" "$tmp/err" "at /discount"
[ ! -e "$tmp/never.json" ] && ok || bad "output written on failure"
check "unknown option" 2 "$bin/apsolve" "$src/models/figure1.json" --no-such-option
check "missing model" 2 "$bin/apsolve" "$tmp/nope.json"
# AP-VI has no evaluation and no initial policy: asking for either is a usage error, not ignored.
check "ap-vi with --evaluation" 2 "$bin/apsolve" "$src/models/figure1.json" --method ap-vi --evaluation sweeps
contains "ap-vi names the evaluation" "$tmp/err" "error: AP-VI .* an evaluation method (sweeps)"
check "ap-vi with --seed" 2 "$bin/apsolve" "$src/models/figure1.json" --method ap-vi --seed 3
contains "ap-vi names the seed" "$tmp/err" "an initial-policy seed (3)"
check "help" 0 "$bin/apsolve" --help
check "evaluate help" 0 "$bin/apsolve" evaluate --help

check "compare baselines" 0 "$bin/apsolve" "$src/models/figure1.json" --compare -o "$tmp/compare.json"
contains "compare lists naive" "$tmp/out" "naive"
contains "compare JSON" "$tmp/compare.json" "augmented-history"
# State-dependent choices: s1 offers only x=0; with c = 2 the held x=1 is released there. Every
# baseline honours the mask, and all of them reach V(s0) = 1 / (1 - 0.81) = 5.263157895.
cat > "$tmp/masked.json" <<'JSON'
{"format": "fa-mdp/1", "name": "release", "discount": 0.9, "states": ["s0", "s1"],
 "factors": [{"name": "x", "values": 2, "persistence": 2}],
 "transitions": [{"state": "s1", "action": [1], "next": null},
                 {"state": "s0", "action": [1], "next": {"s1": 1}, "reward": 1},
                 {"state": "*", "action": "*", "next": {"s0": 1}}]}
JSON
check "compare a masked model" 0 "$bin/apsolve" "$tmp/masked.json" --compare -o "$tmp/compare-masked.json"
for method in ap-pi exhaustive augmented augmented-history naive stationary; do
  contains "masked compare: $method" "$tmp/out" "^$method  *5.263157"
done
if grep -q skipped "$tmp/compare-masked.json"; then bad "masked compare skipped a method"; else ok; fi
check "budget refusal" 2 "$bin/apsolve" "$src/models/figure1.json" --method augmented-history --budget 1000
check "augmented baseline" 0 "$bin/apsolve" "$src/models/figure1.json" --method augmented -o "$tmp/aug.json"
check "evaluate augmented policy" 0 "$bin/apsolve" evaluate "$src/models/figure1.json" "$tmp/aug.json"
contains "augmented policy value" "$tmp/out" "objective   14.7018378"
check "dot of the naive policy" 0 "$bin/apsolve" "$src/models/figure1.json" --method naive --dot "$tmp/naive graph.dot" -q
contains "naive graph visits s1" "$tmp/naive graph.dot" 's1\\nt=1'
if grep -q 's3' "$tmp/naive graph.dot"; then bad "naive graph reaches s3"; else ok; fi
check "dot of AP-PI" 0 "$bin/apsolve" "$src/models/figure1.json" --dot "$tmp/appi.dot" -q
contains "AP-PI graph reaches s3" "$tmp/appi.dot" 's3\\nt=0'
check "apgen random" 0 "$bin/apgen" random --states 30 --sizes 2,3 --persistence 2,3 --successors 3 --seed 4 -o "$tmp/r.cbor"
check "solve generated CBOR" 0 "$bin/apsolve" "$tmp/r.cbor" --evaluation direct
check "apgen traffic" 0 "$bin/apgen" traffic --rows 1 --cols 2 --persistence 2,3 -o "$tmp/t.msgpack"
check "solve generated MessagePack" 0 "$bin/apsolve" "$tmp/t.msgpack" --method ap-vi
check "apbench quick" 0 "$bin/apbench" --quick
contains "bench prints the gather bound" "$tmp/out" "gather bound"

# File names with spaces and both kinds of quote: output, --dot and the PNG Graphviz renders
# (dot is spawned without a shell, so nothing in a name is interpreted).
odd="$tmp/it's a \"quoted\" name"
check "output to an odd name" 0 "$bin/apsolve" "$src/models/figure1.json" -q -o "$odd.json"
contains "odd-named solution" "$odd.json" '"format": "ap-solution/1"'
check "evaluate from an odd name" 0 "$bin/apsolve" evaluate "$src/models/figure1.json" "$odd.json"
check "dot to an odd name" 0 "$bin/apsolve" "$src/models/figure1.json" -q --dot "$odd.dot"
contains "odd-named DOT" "$odd.dot" 'digraph'
if command -v dot >/dev/null; then
  [ -s "$odd.dot.png" ] && ok || bad "no PNG for an odd name"
fi
# A relative name that starts with '-' is a file for Graphviz too, not an option.
if command -v dot >/dev/null; then
  (cd "$tmp" && "$bin/apsolve" "$src/models/figure1.json" -q --dot -dash.dot) &&
    [ -s "$tmp/-dash.dot.png" ] && ok || bad "no PNG for a name starting with -"
fi
cp "$src/models/figure1.json" "$odd model.json"
check "model from an odd name" 0 "$bin/apsolve" "$odd model.json" -q -o "$odd out.cbor"
[ -s "$odd out.cbor" ] && ok || bad "no CBOR for an odd name"

# A closed standard output ends the run quietly, without a crash or a signal status.
"$bin/apsolve" "$src/models/figure1.json" --compare | head -1 >/dev/null; got=${PIPESTATUS[0]}
[ "$got" -eq 0 ] && ok || bad "closed stdout (table): exit $got"
"$bin/apsolve" "$src/models/figure1.json" -o - | head -c 10 >/dev/null; got=${PIPESTATUS[0]}
[ "$got" -eq 0 ] && ok || bad "closed stdout (JSON): exit $got"

# SIGINT and SIGTERM during a long solve: a clean stop, 130/143, and no output file. The model
# (tests/endless_model.py) cannot be solved to 1e-6 in hours on any machine, and the cap is
# lifted. The signal goes once the solve shows its progress line (the cycles are running) and
# the handler is installed (/proc), never after a sleep.
python3 "$src/tests/endless_model.py" "$tmp/long.json"
for sig in INT TERM; do
  want=130; [ "$sig" = TERM ] && want=143
  : >"$tmp/err"
  "$bin/apsolve" "$tmp/long.json" --method ap-vi --tolerance 1e-6 --max-iterations 1000000000000000 --progress \
    -o "$tmp/interrupted.json" >"$tmp/out" 2>"$tmp/err" & pid=$!
  wait_text "$pid" "$tmp/err" "ap-vi: iteration "; wait_caught "$pid" "$(kill -l "$sig")"; kill -"$sig" "$pid"
  wait "$pid"; got=$?
  contains "SIG$sig: progress shown" "$tmp/err" "ap-vi: iteration [0-9]* sweeps"
  [ "$got" -eq "$want" ] && ok || { bad "SIG$sig: exit $got, expected $want"; cat "$tmp/err"; }
  contains "SIG$sig message" "$tmp/err" "interrupted by SIG$sig: stopped cleanly, nothing written"
  if ls "$tmp" | grep -q interrupted; then bad "SIG$sig left $(ls "$tmp" | grep interrupted)"; else ok; fi
done

# SIGINT during an unbounded property check (issue 30): 130, the one message, no output and no
# temporary. a <-> b swap with probability 1e-12 a step, so relative value iteration's gain
# bracket narrows by a factor 1 - 1e-12 a sweep: 1e-6 takes some 1e13 sweeps (hours), and the cap
# is lifted. The signal goes once the check shows its progress line (the sweeps are running)
# and the handler is installed (/proc), never after a sleep.
printf '%s' '{"format": "fa-mdp/1", "name": "slow-swap", "states": ["a", "b"],
  "factors": [{"name": "x", "values": 2, "persistence": 2}],
  "transitions": [{"state": "a", "action": "*", "next": {"a": 0.999999999999, "b": 1e-12}, "reward": 0},
                  {"state": "b", "action": "*", "next": {"b": 0.999999999999, "a": 1e-12}, "reward": 1}]}' >"$tmp/swap.json"
: >"$tmp/err"
"$bin/apsolve" "$tmp/swap.json" --property 'Rmax=? [ LRA ]' --tolerance 1e-6 --max-iterations 1000000000000000 \
  --progress -o "$tmp/interrupted-lra.json" >"$tmp/out" 2>"$tmp/err" & pid=$!
wait_text "$pid" "$tmp/err" "relative value iteration: iteration "; wait_caught "$pid" 2; kill -INT "$pid"; wait "$pid"; got=$?
[ "$got" -eq 130 ] && ok || { bad "property SIGINT: exit $got, expected 130"; cat "$tmp/err"; }
contains "property progress shown" "$tmp/err" "relative value iteration: iteration [0-9]* sweeps"
contains "property SIGINT message" "$tmp/err" "interrupted by SIGINT: stopped cleanly, nothing written"
if ls -a "$tmp" | grep -q interrupted; then bad "property SIGINT left $(ls -a "$tmp" | grep interrupted)"; else ok; fi
[ ! -s "$tmp/out" ] && ok || bad "property SIGINT printed a summary: $(cat "$tmp/out")"

# PRISM's explicit files (tests/explicit/choose.*, values derived in tests/test_explicit_reader.cpp):
# Pmax 0.9, and 0.225 when the choice is held for 3 steps; convert to fa-mdp/1 and back.
ex="$src/tests/explicit"
check "explicit Pmax" 0 "$bin/apsolve" "$ex/choose.tra" --labels "$ex/choose.lab" --property 'Pmax=? [ F "goal" ]'
contains "explicit Pmax value" "$tmp/out" "result      0.9 "
check "explicit Pmax, persistence 3" 0 "$bin/apsolve" "$ex/choose.tra" --labels "$ex/choose.lab" --persistence 3 \
  --property 'Pmax=? [ F "goal" ]'
contains "persistence 3 value" "$tmp/out" "result      0.225 "
contains "persistence 3 period" "$tmp/out" "L = 3"
check "explicit Rmax, Storm dialect" 0 "$bin/apsolve" "$ex/storm/choose.tra" --labels "$ex/storm/choose.lab" \
  --state-rewards "$ex/storm/choose.state.rew" --transition-rewards "$ex/storm/choose.trans.rew" --property 'Rmax=? [ F "done" ]'
contains "explicit Rmax value" "$tmp/out" "result      12.5 "
check "convert explicit" 0 "$bin/apsolve" convert "$ex/choose.tra" --labels "$ex/choose.lab" --state-rewards "$ex/choose.srew" \
  --transition-rewards "$ex/choose.trew" --states "$ex/choose.sta" "$tmp/choose.json"
check "converted Rmax" 0 "$bin/apsolve" "$tmp/choose.json" --persistence 3 --property 'Rmax=? [ F "done" ]'
contains "converted Rmax value, persistence 3" "$tmp/out" "result      7.25 "
# --compare on a property: the AP route (product over (t, s, x)) and the product route (the
# augmented baseline, (t, s, previous action)) both give 0.225, the other baselines are skipped.
check "compare property" 0 "$bin/apsolve" "$ex/choose.tra" --labels "$ex/choose.lab" --persistence 3 \
  --property 'Pmax=? [ F "goal" ]' --compare -o "$tmp/compare-property.json"
contains "compare property: ap-pi row" "$tmp/out" "ap-pi                       0.225            0              \[0.225, 0.225\]        20"
contains "compare property: augmented row" "$tmp/out" "augmented                   0.225 .*\[0.225, 0.225\]        16"
contains "compare property: skipped" "$tmp/out" "naive              skipped: answers the discounted objective only"
contains "compare property JSON" "$tmp/compare-property.json" '"property": "Pmax=? \[ F \\"goal\\" \]"'
check "property by the augmented baseline" 0 "$bin/apsolve" "$src/models/figure1.json" --method augmented \
  --property 'Pmax=? [ F<=6 "goal" ]' -o "$tmp/prop6-augmented.json"
contains "augmented property result" "$tmp/out" "result      1   certified enclosure \[1, 1\]"
contains "augmented property route" "$tmp/prop6-augmented.json" '"route": "augmented"'
check "simulate the augmented route's policy" 0 "$bin/apsolve" simulate "$src/models/figure1.json" "$tmp/prop6-augmented.json" --episodes 50
contains "augmented route's policy agrees" "$tmp/out" "agreement   exact value inside the 95% interval"
check "property by another baseline refused" 2 "$bin/apsolve" "$src/models/figure1.json" --method naive --property 'Pmax=? [ F "goal" ]'
contains "property baseline message" "$tmp/err" "the naive method answers the discounted objective only"
check "explicit discounted objective refused" 2 "$bin/apsolve" "$ex/choose.tra"
check "persistence count refused" 2 "$bin/apsolve" "$ex/choose.tra" --persistence 2,3 --property 'Pmax=? [ F "init" ]'
contains "persistence count message" "$tmp/err" "the model has 1 action factor"
# Storm's DRN (tests/explicit/choose.drn, the same model) and the writers: DRN and back.
check "DRN Rmax, reward model chosen" 0 "$bin/apsolve" "$ex/choose.drn" --reward-model cost --property 'Rmax=? [ F "done" ]'
contains "DRN Rmax value" "$tmp/out" "result      12.5 "
check "DRN with two reward models and none chosen refused" 2 "$bin/apsolve" "$ex/choose.drn" --property 'Pmax=? [ F "goal" ]'
check "convert to DRN" 0 "$bin/apsolve" convert "$ex/choose.tra" --labels "$ex/choose.lab" --state-rewards "$ex/choose.srew" \
  --transition-rewards "$ex/choose.trew" "$tmp/choose.drn"
check "the written DRN's Rmax" 0 "$bin/apsolve" "$tmp/choose.drn" --property 'Rmax=? [ F "done" ]'
contains "written DRN Rmax value" "$tmp/out" "result      12.5 "
check "convert to Storm's dialect" 0 "$bin/apsolve" convert "$tmp/choose.drn" --dialect storm "$tmp/storm.tra"
check "the written Storm files' Rmax" 0 "$bin/apsolve" "$tmp/storm.tra" --labels "$tmp/storm.lab" \
  --transition-rewards "$tmp/storm.trans.rew" --property 'Rmax=? [ F "done" ]'
contains "written Storm Rmax value" "$tmp/out" "result      12.5 "
printf '{"format": "fa-mdp/1", "discount": 0.5, "states": 1, "factors": [{"values": 1}], "transitions": [{"state": 0, "action": "*", "next": {"0": 1}, "reward": -1}]}' > "$tmp/negative.json"
check "a negative reward refused by the explicit writer" 2 "$bin/apsolve" convert "$tmp/negative.json" "$tmp/negative.drn"
contains "negative reward message" "$tmp/err" "explicit reward structures are not negative"
[ ! -e "$tmp/negative.drn" ] && ok || bad "negative.drn written"
check "export chain" 0 "$bin/apsolve" "$ex/choose.tra" --labels "$ex/choose.lab" --persistence 3 \
  --property 'Pmax=? [ F "goal" ]' --export-chain "$tmp/chain.tra"
check "the exported chain's P" 0 "$bin/apsolve" "$tmp/chain.tra" --labels "$tmp/chain.lab" --states "$tmp/chain.sta" \
  --property 'P=? [ F "goal" ]'
contains "exported chain value" "$tmp/out" "result      0.225 "
check "export chain of a bounded property refused" 2 "$bin/apsolve" "$ex/choose.tra" --labels "$ex/choose.lab" \
  --property 'Pmax=? [ F<=3 "goal" ]' --export-chain "$tmp/bounded.drn"
[ ! -e "$tmp/bounded.drn" ] && ok || bad "bounded.drn written"
check "companion without .tra refused" 2 "$bin/apsolve" "$src/models/figure1.json" --labels "$ex/choose.lab"

finish
