#!/usr/bin/env bash
# apsolve-mpi --property against apsolve --property under mpirun -n 1, 2, 3: the step-bounded
# properties (F<=k, U<=k, C<=k, max and min) on Figure 1, random models with labels (L = 2 and
# L = 6, one with state-dependent choices), as JSON (every rank loads it) and as .fab (every
# rank reads its range), with --order rcm: the same result, bounds and values to 1e-12 and the
# same step rules and policy; Pmin and Pmax of F and U there and on a model whose end components
# span the ranks, and Rmin and Rmax of F there and on a model with zero-reward end components
# across the ranks and infinite values: enclosures that overlap and meet the tolerance, "inf"
# where apsolve has it; Rmax and Rmin of LRA and S on multichain models (with and without
# persistence, masked, JSON and .fab) and a chain's R=? [ S ]: enclosures that overlap and meet
# the tolerance; the written solutions accepted by apsolve simulate; the graph gathered for
# LRA over the memory limit and bad input exit 2, nothing written.
set -u
bin="$1"; src="$2"; mpirun="$3"
. "$(dirname "${BASH_SOURCE[0]}")/../lib.sh"
mpi() { local n="$1"; shift; "$mpirun" -n "$n" --oversubscribe "$bin/apsolve-mpi" "$@"; }

# compare SERIAL DISTRIBUTED: the same property solution. Bounded: result, bounds, values to
# 1e-12, policy and step rules equal. Unbounded: the enclosures overlap, each within the
# tolerance 1e-6, and the values agree to it.
compare() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
problems = []
bounded = "step_policy" in a
if set(a) - set(b) - {"threads"}: problems.append(f"keys missing: {sorted(set(a) - set(b))}")
for k in ("format", "method", "property", "state_order", "converged") + (("policy", "step_policy") if bounded else ()):
    if a.get(k) != b.get(k): problems.append(f"{k} differs")
def gap(x, y): return 0.0 if x == y else abs(float(x) - float(y))  # "inf": infinite, both or neither
tol = 1e-12 if bounded else 1e-6
if gap(a["result"], b["result"]) > tol: problems.append(f"result {a['result']} vs {b['result']}")
(al, ah), (bl, bh) = ([float(x) for x in d["bounds"]] for d in (a, b))
if bounded and max(gap(al, bl), gap(ah, bh)) > tol: problems.append("bounds differ")
if not bounded and (bl > ah + 1e-12 or al > bh + 1e-12 or bh - bl > tol or (al == ah) != (bl == bh) and ah == float("inf")):
    problems.append(f"enclosures {a['bounds']} {b['bounds']}")
worst = max(gap(a["values"][s], b["values"][s]) for s in a["state_order"])
if worst > tol: problems.append(f"values differ by {worst}")
if b.get("ranks") is None: problems.append("no ranks")
print("; ".join(problems) if problems else f"ok: result {float(b['result']):.12g}, worst value gap {worst:.2g}")
sys.exit(1 if problems else 0)
PY
}

# Labels for a generated model: goal every 7th state, safe all but every 3rd, as state indices.
label() {
  /usr/bin/python3 - "$1" "$2" "${3:-}" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
n = doc["states"] if isinstance(doc["states"], int) else len(doc["states"])
doc["labels"] = {"goal": [s for s in range(n) if s % 7 == 3], "safe": [s for s in range(n) if s % 3 != 1]}
if sys.argv[3] == "mask":  # state-dependent choices: about a quarter of the pairs unavailable
    for rule in doc["transitions"]:
        s, a = int(rule["state"]), rule["action"]
        if any(a) and (s * 7 + sum((i + 2) * v for i, v in enumerate(a))) % 4 == 1:
            rule["next"] = None
            rule.pop("reward", None)
json.dump(doc, open(sys.argv[2], "w"))
PY
}

# rings SOURCE OUT: end components among the undecided states for Pmax (as two_rings in
# test_properties.cpp): state 0 the goal, 1 a trap; joint action 0 walks one of two rings (each
# spans the ranks), every other action reaches the goal with q, the other ring with r, else the trap.
rings() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
n = doc["states"] if isinstance(doc["states"], int) else len(doc["states"])
sizes = [f["values"] if isinstance(f["values"], int) else len(f["values"]) for f in doc["factors"]]
h = 2 + (n - 2) // 2
rules = []
for s in range(n):
    for a in range(sizes[0] * sizes[1]):
        act = [a // sizes[1], a % sizes[1]]
        if s <= 1: nxt = {str(s): 1.0}
        elif a == 0: nxt = {str(2 if s + 1 == h else h if s + 1 == n else s + 1): 1.0}
        else:
            q, r = 0.05 + 0.4 * ((s * 7 + a * 13) % 11) / 10, 0.1 + 0.3 * ((s * 5 + a * 3) % 7) / 6
            other = h + (s - 2) % (n - h) if s < h else 2 + (s - h) % (h - 2)
            nxt = {"0": q, "1": 1 - q - r, str(other): r}
        rules.append({"state": s, "action": act, "next": nxt})
doc["transitions"] = rules
doc["labels"] = {"goal": [0], "safe": [s for s in range(n) if s % 5 != 4]}
doc["initial"] = {str(s): 1 / n for s in range(n)}
json.dump(doc, open(sys.argv[2], "w"))
PY
}

# zrings SOURCE OUT: rings with zero-reward walks (Rmin's end components across the ranks) and
# infinite values (as zero_rings in test_properties.cpp): the walk earns 0, the other actions 1
# .. 2; where (s + a) % 3 == 0 the share beside goal and ring goes to the trap, else along the ring.
zrings() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
n = len(doc["initial"])
h = 2 + (n - 2) // 2
for rule in doc["transitions"]:
    s, a = int(rule["state"]), rule["action"][0] * 2 + rule["action"][1]
    nxt = rule["next"]
    if s > 1 and a > 0:
        step = str(2 if s + 1 == h else h if s + 1 == n else s + 1)
        share = nxt.pop("1")
        if (s + a) % 3 == 0: nxt["1"] = share
        else: nxt[step] = nxt.get(step, 0.0) + share
        rule["reward"] = 1 + ((s * 3 + a) % 5) / 4
json.dump(doc, open(sys.argv[2], "w"))
PY
}

"$bin/apgen" -q -o "$tmp/r2.json" random --states 200 --sizes 2,3 --persistence 1,2 --successors 4 --seed 3 || bad "apgen r2"
"$bin/apgen" -q -o "$tmp/r6.json" random --states 120 --sizes 2,2 --persistence 2,3 --successors 3 --seed 5 || bad "apgen r6"
label "$tmp/r2.json" "$tmp/rand2.json" || bad "label r2"
label "$tmp/r6.json" "$tmp/rand6.json" || bad "label r6"
label "$tmp/r2.json" "$tmp/masked.json" mask || bad "label masked"
rings "$tmp/r6.json" "$tmp/rings.json" || bad "rings"
zrings "$tmp/rings.json" "$tmp/zrings.json" || bad "zrings"
"$bin/apgen" -q -o "$tmp/r1.json" random --states 150 --sizes 3,2 --successors 3 --seed 7 || bad "apgen r1"
label "$tmp/r1.json" "$tmp/rand1.json" || bad "label r1"
"$bin/apsolve" convert "$tmp/rand6.json" "$tmp/rand6.fab" >/dev/null || bad "convert rand6"
"$bin/apsolve" convert "$tmp/masked.json" "$tmp/masked.fab" >/dev/null || bad "convert masked"

f1="$src/models/figure1.json"
props_f1=('Pmax=? [ F<=5 "goal" ]' 'Pmax=? [ F<=6 "goal" ]' 'Pmin=? [ F<=9 "goal" ]' 'Rmax=? [ C<=7 ]' 'Rmin=? [ C<=4 ]'
          'Pmax=? [ !"deadlock" U<=6 "goal" ]' 'Pmin=? [ F "goal" ]' 'Pmax=? [ F "goal" ]' 'Rmin=? [ F "goal" ]'
          'Rmax=? [ F "goal" ]')
props_r=('Pmax=? [ F<=8 "goal" ]' 'Pmin=? [ F<=5 "goal" | !"safe" ]' 'Pmax=? [ "safe" U<=7 "goal" ]'
         'Pmin=? [ "safe" U<=4 "goal" ]' 'Rmax=? [ C<=6 ]' 'Rmin=? [ C<=9 ]' 'Pmin=? [ "safe" U "goal" ]'
         'Pmin=? [ F "goal" | !"safe" ]' 'Pmax=? [ "safe" U "goal" ]' 'Rmin=? [ F "goal" ]' 'Rmax=? [ F "goal" ]')
props_rings=('Pmax=? [ F "goal" ]' 'Pmax=? [ "safe" U "goal" ]' 'Pmin=? [ F "goal" ]' 'Pmax=? [ F<=9 "goal" ]'
             'Pmax=? [ !"deadlock" U "goal" ]')
specs=("1:" "2:" "3:" "3:--order rcm" "2:--order rcm")
k=0
run_case() {  # run_case MODEL PROPERTY
  local model="$1" prop="$2" name spec n opts
  name="$(basename "$model") $prop"
  check "apsolve $name" 0 "$bin/apsolve" "$model" -q --threads 1 --property "$prop" -o "$tmp/serial.json"
  spec="${specs[$((k % 5))]}"; n=${spec%%:*}; opts=${spec#*:}
  # shellcheck disable=SC2086
  check "apsolve-mpi -n $n $name $opts" 0 mpi "$n" "$model" -q $opts --property "$prop" -o "$tmp/dist.json"
  if result=$(compare "$tmp/serial.json" "$tmp/dist.json"); then ok; else bad "-n $n $name $opts: $result"; fi
  k=$((k + 1))
}
for p in "${props_f1[@]}"; do run_case "$f1" "$p"; done
# A Markov chain's P=? (min and max agree; the min route, no end components to collapse).
"$bin/apsolve" convert "$src/tests/explicit/walk.tra" --labels "$src/tests/explicit/walk.lab" "$tmp/walk.fab" >/dev/null ||
  bad "convert walk"
run_case "$tmp/walk.fab" 'P=? [ F "goal" ]'
run_case "$tmp/walk.fab" 'P=? [ !"deadlock" U "goal" ]' 
for model in "$tmp/rand2.json" "$tmp/rand6.fab" "$tmp/masked.json" "$tmp/masked.fab"; do
  for p in "${props_r[@]}"; do run_case "$model" "$p"; done
done
# The end components (two rings) span the ranks: five cases, so every spec of ranks and order.
for p in "${props_rings[@]}"; do run_case "$tmp/rings.json" "$p"; done
# R[F]: zero-reward rings across the ranks (Rmin), infinite values (the trap; Rmax on the rings),
# a model without persistence, a chain's R=?.
for p in 'Rmin=? [ F "goal" ]' 'Rmax=? [ F "goal" ]' 'Rmin=? [ F "goal" | "safe" ]'; do
  run_case "$tmp/rings.json" "$p"; run_case "$tmp/zrings.json" "$p"
done
for p in 'Rmin=? [ F "goal" ]' 'Rmax=? [ F "goal" ]'; do run_case "$tmp/rand1.json" "$p"; done
run_case "$tmp/walk.fab" 'R=? [ F "goal" ]'

# R[LRA] and R[S]: multichain models (deterministic random ones: many cycles with different
# gains; the rings with absorbing goal and trap), with and without persistence, masked, JSON
# and .fab, every spec of ranks and order; a chain's R=? [ S ].
# grings: zrings with gains: the goal earns 2 a step, the trap 1, the ring walk 0 (an end
# component across the ranks), so the states' optimal gains differ (multichain).
/usr/bin/python3 - "$tmp/zrings.json" "$tmp/grings.json" <<'PY' || bad "grings"
import json, sys
doc = json.load(open(sys.argv[1]))
for rule in doc["transitions"]:
    if int(rule["state"]) <= 1: rule["reward"] = 2.0 - int(rule["state"])
json.dump(doc, open(sys.argv[2], "w"))
PY
"$bin/apgen" -q -o "$tmp/d2.json" random --states 90 --sizes 2,3 --persistence 1,2 --successors 1 --seed 4 || bad "apgen d2"
"$bin/apgen" -q -o "$tmp/d1.json" random --states 80 --sizes 2,2 --successors 1 --seed 8 || bad "apgen d1"
"$bin/apsolve" convert "$tmp/d2.json" "$tmp/d2.fab" >/dev/null || bad "convert d2"
for model in "$f1" "$tmp/d2.json" "$tmp/d2.fab" "$tmp/d1.json" "$tmp/rand6.fab" "$tmp/masked.json" "$tmp/masked.fab" \
             "$tmp/rings.json" "$tmp/grings.json"; do
  for p in 'Rmax=? [ LRA ]' 'Rmin=? [ S ]' 'Rmax=? [ S ]' 'Rmin=? [ LRA ]' 'Rmax=? [ LRA ]'; do run_case "$model" "$p"; done
done
run_case "$tmp/walk.fab" 'R=? [ S ]'
# The multichain gains differ from state to state.
check "grings LRA on 3 ranks" 0 mpi 3 "$tmp/grings.json" -q --property 'Rmin=? [ LRA ]' -o "$tmp/glra.json"
/usr/bin/python3 - "$tmp/glra.json" <<'PY' && ok || bad "grings: a single gain, not multichain"
import json, sys
v = [float(x) for x in json.load(open(sys.argv[1]))["values"].values()]
sys.exit(0 if max(v) - min(v) > 1e-2 else 1)
PY

# Figure 1 under persistence (2, 3): the goal is certain by step 6, not by step 5 (README).
check "figure1 F<=6 on 3 ranks" 0 mpi 3 "$f1" --property 'Pmax=? [ F<=6 "goal" ]' -o "$tmp/f1.json"
contains "figure1 F<=6 result" "$tmp/out" "^result      1   certified enclosure \[1, 1\]"
contains "figure1 F<=6 product" "$tmp/out" "product: 60 nodes, 96 rows"
[ "$(grep -c "^result" "$tmp/out")" -eq 1 ] && ok || bad "only rank 0 prints"
# The written solution is a property solution that apsolve simulates (its step rules).
check "simulate the distributed solution" 0 "$bin/apsolve" simulate "$f1" "$tmp/f1.json" --episodes 2000 --seed 1
contains "simulation agrees" "$tmp/out" "exact value inside the 95% interval"
# simulated NAME N SOURCE SOLVED PROPERTY SEED [EPISODES HORIZON]: apsolve-mpi -n N on SOLVED
# (the model, or its .fab) writes $tmp/sol.json, which apsolve simulate of SOURCE finds in its
# 95% interval.
simulated() {
  check "$1 on $2 ranks" 0 mpi "$2" "$4" -q --property "$5" -o "$tmp/sol.json"
  check "simulate $1" 0 "$bin/apsolve" simulate "$3" "$tmp/sol.json" --episodes "${7:-4000}" --seed "$6" \
    ${8:+--horizon "$8"}
  contains "$1: simulation agrees" "$tmp/out" "exact value inside the 95% interval"
}
simulated "masked C<=6" 2 "$tmp/masked.json" "$tmp/masked.fab" 'Rmax=? [ C<=6 ]' 2
simulated "masked Pmin U" 3 "$tmp/masked.json" "$tmp/masked.fab" 'Pmin=? [ "safe" U "goal" ]' 3
check "evaluate the unbounded solution" 0 "$bin/apsolve" evaluate "$tmp/masked.json" "$tmp/sol.json" -q
# Pmax with end components across 3 ranks: the written policy walks each ring to its best exit.
simulated "rings Pmax F" 3 "$tmp/rings.json" "$tmp/rings.json" 'Pmax=? [ F "goal" ]' 4
# Rmin with zero-reward end components across 3 ranks: the written policy leaves each ring.
simulated "zrings Rmin F" 3 "$tmp/zrings.json" "$tmp/zrings.json" 'Rmin=? [ F "goal" | "safe" ]' 5
simulated "masked Rmin F" 2 "$tmp/masked.json" "$tmp/masked.fab" 'Rmin=? [ F "goal" ]' 6
# R[LRA]: the written policies (phase 0 at step 0, periodic) simulated over 20,000 steps (an
# H-step average is off the gain by about span(h) / H; the rings' optimal policies take
# thousands of steps to be absorbed, so they are simulated on the fast-mixing random model).
simulated "rand6 Rmax LRA" 3 "$tmp/rand6.json" "$tmp/rand6.fab" 'Rmax=? [ LRA ]' 4 400 20000
simulated "rand6 Rmin S" 2 "$tmp/rand6.json" "$tmp/rand6.json" 'Rmin=? [ S ]' 5 400 20000
check "gathered part over the memory limit" 2 mpi 3 "$tmp/rings.json" --memory-limit 300K --property 'Pmax=? [ F "goal" ]' \
  -o "$tmp/never.json"
contains "gathered memory message" "$tmp/err" "undecided part of the product gathered on every rank"
[ "$(grep -c "error:" "$tmp/err")" -eq 1 ] && ok || bad "one message for the gathered part"
[ ! -e "$tmp/never.json" ] && ok || bad "output written over the gathered memory limit"

"$bin/apgen" -q -o "$tmp/neg.json" random --states 40 --sizes 2 --persistence 1 --successors 2 --reward-min -1 --seed 2 || bad "apgen neg"
label "$tmp/neg.json" "$tmp/negl.json" || bad "label neg"
check "R[F] with negative rewards" 2 mpi 2 "$tmp/negl.json" --property 'Rmin=? [ F "goal" ]' -o "$tmp/never.json"
contains "negative reward message" "$tmp/err" "R\[F\] needs rewards that are not negative"
[ "$(grep -c "error:" "$tmp/err")" -eq 1 ] && ok || bad "one message for the negative reward"

# LRA (and S): the whole product's graph gathered on rank 0 over the memory limit; a malformed
# long-run property.
check "LRA graph over the memory limit" 2 mpi 3 "$tmp/rand2.json" --memory-limit 600K --property 'Rmax=? [ LRA ]' \
  -o "$tmp/never.json"
contains "LRA gathered memory message" "$tmp/err" "rank 0: the graph of the product gathered on rank 0 for its end components"
[ "$(grep -c "error:" "$tmp/err")" -eq 1 ] && ok || bad "one message for the LRA graph"
[ ! -e "$tmp/never.json" ] && ok || bad "output written over the LRA graph's memory limit"
check "R=? [ S ] with choices" 2 mpi 2 "$f1" --property 'R=? [ S ]' -o "$tmp/never.json"
contains "R=? [ S ] message" "$tmp/err" "needs a Markov chain"
check "malformed LRA" 2 mpi 2 "$f1" --property 'Rmax=? [ LRA "goal" ]' -o "$tmp/never.json"
contains "malformed LRA message" "$tmp/err" "at column"
[ ! -e "$tmp/never.json" ] && ok || bad "output written for a bad LRA property"
# Bad input.
check "unknown label" 2 mpi 3 "$f1" --property 'Pmax=? [ F<=3 "nowhere" ]' -o "$tmp/never.json"
contains "unknown label message" "$tmp/err" 'at column 15: the model defines no label "nowhere"'
[ "$(grep -c "error:" "$tmp/err")" -eq 1 ] && ok || bad "one message for the unknown label"
check "malformed property" 2 mpi 2 "$f1" --property 'Pmax=? [ F<= "goal" ]' -o "$tmp/never.json"
contains "malformed property message" "$tmp/err" "at column"
check "P=? with choices" 2 mpi 2 "$tmp/rand2.json" --property 'P=? [ F<=3 "goal" ]' -o "$tmp/never.json"
contains "P=? message" "$tmp/err" "needs a Markov chain"
check "property with ap-vi" 2 mpi 2 "$f1" --method ap-vi --property 'Pmax=? [ F<=3 "goal" ]' -o "$tmp/never.json"
check "property over the memory limit" 2 mpi 2 "$tmp/rand2.json" --memory-limit 200K --property 'Pmax=? [ F<=5000 "goal" ]' \
  -o "$tmp/never.json"
contains "memory limit message" "$tmp/err" "decision rules"
[ ! -e "$tmp/never.json" ] && ok || bad "output written on bad input"

finish "mpi_properties"
