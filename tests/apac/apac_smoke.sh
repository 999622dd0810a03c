#!/usr/bin/env bash
# Smoke test of apac-train: every algorithm on every built-in task and on a tabular model for
# a few hundred steps (CSV shape and finite numbers), determinism given the seed, the JSON
# config, --help naming every task, the saved policy and its replay (--evaluate), the authors'
# settings as options, and exit status 2 with one message for bad input.
set -euo pipefail
bin=$1 src=$2 out=$3
rm -rf "$out" && mkdir -p "$out"
fail() { echo "apac_smoke: FAIL: $*" >&2; exit 1; }
tasks=$("$bin" --list-tasks)
[ -n "$tasks" ] || fail "no built-in tasks"
for task in $tasks "$src/models/figure1.json"; do
  for alg in ap-ac sac sac-ap-env sac-l sac-l-compact; do
    name=$(basename "$task" .json)-$alg
    start=$SECONDS
    "$bin" --task "$task" --algorithm "$alg" --steps 300 --start-steps 100 --update-after 100 --eval-every 150 \
      --eval-episodes 1 --seed 2 --quiet --csv "$out/$name.csv" || fail "$name exited $?"
    rows=$(($(wc -l < "$out/$name.csv") - 1))
    [ "$rows" -eq 2 ] || fail "$name: $rows evaluation rows, expected 2"
    if grep -qiE "nan|inf" "$out/$name.csv"; then fail "$name: non-finite numbers"; fi
    echo "apac_smoke: $name ok ($((SECONDS - start)) s): $(tail -1 "$out/$name.csv" | cut -d, -f1-5)"
  done
done

# Tabular tasks carry the exact objective of the greedy policy (last column); others leave it empty.
exact=$(tail -1 "$out/figure1-ap-ac.csv" | awk -F, '{print $11}')
[[ "$exact" =~ ^[0-9.]+$ ]] || fail "figure1 ap-ac: exact_objective '$exact'"
[ -z "$(tail -1 "$out/figure1-sac-l.csv" | awk -F, '{print $11}')" ] || fail "sac-l has no exact objective"
echo "apac_smoke: exact objective column ok ($exact)"

# Same seed, same numbers (the seconds column aside).
# Not `echo | head -1`: under pipefail, echo writing its second line after head exits is SIGPIPE.
first=${tasks%%$'\n'*}
for i in 1 2; do
  "$bin" --task "$first" --algorithm ap-ac --steps 250 --start-steps 50 --update-after 50 --eval-every 125 \
    --eval-episodes 2 --seed 5 --quiet --csv "$out/det$i.csv"
done
diff <(cut -d, -f1-9 "$out/det1.csv") <(cut -d, -f1-9 "$out/det2.csv") > /dev/null ||
  fail "two runs with seed 5 differ"
echo "apac_smoke: deterministic given the seed"

# --help names every task (sumo-2x2 included when it is built).
help=$("$bin" --help)
for task in $tasks; do
  grep -q -- "$task" <<< "$help" || fail "--help does not name $task"
done
echo "apac_smoke: --help names $(echo $tasks | wc -w) tasks"

# The final actor is saved beside the CSV; replayed on its evaluation's seeds it gives that
# evaluation's returns, and twice the same; --trajectory holds one episode's steps.
[ -e "$out/det1.policy" ] || fail "no det1.policy beside det1.csv"
"$bin" --evaluate "$out/det1.policy" --task "$first" --episodes 2 --quiet --csv "$out/replay1.csv" \
  --trajectory "$out/trajectory.csv"
"$bin" --evaluate "$out/det1.policy" --task "$first" --episodes 2 --quiet > "$out/replay2.csv"
cmp -s "$out/replay1.csv" "$out/replay2.csv" || fail "two replays differ"
[ "$(($(wc -l < "$out/replay1.csv") - 1))" = 2 ] || fail "replay rows: $(cat "$out/replay1.csv")"
replayed=$(awk -F, 'NR > 1 {s += $2} END {printf "%.6f", s / (NR - 1)}' "$out/replay1.csv")
logged=$(tail -1 "$out/det1.csv" | cut -d, -f3)
awk -v a="$replayed" -v b="$logged" 'BEGIN {d = a - b; exit !(d < 2e-6 && d > -2e-6)}' ||
  fail "replayed mean $replayed, the run's last evaluation $logged"
steps=$(awk -F, 'NR == 2 {print $4}' "$out/replay1.csv")
[ "$(($(wc -l < "$out/trajectory.csv") - 1))" = "$steps" ] || fail "trajectory rows, expected $steps"
reward=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; ++i) if ($i == "reward") c = i} NR > 1 {s += $c} END {printf "%.9g", s}' "$out/trajectory.csv")
first_return=$(awk -F, 'NR == 2 {print $2}' "$out/replay1.csv")
awk -v a="$reward" -v b="$first_return" 'BEGIN {d = a - b; exit !(d < 1e-4 && d > -1e-4)}' ||
  fail "trajectory rewards add up to $reward, the episode's return is $first_return"
"$bin" --evaluate "$out/det1.policy" --task "$first" --episodes 2 --seed 9 --quiet > "$out/replay9.csv"
[ "$(($(wc -l < "$out/replay9.csv") - 1))" = 2 ] || fail "replay with --seed"
echo "apac_smoke: policy replay ok (mean $replayed over 2 episodes, $steps steps in the trajectory)"

# The authors' settings as options: softplus std, time-limit ends stored as terminal, SAC v1;
# checkpoints at their own interval without the buffer.
for alg in sac sac-l; do
  "$bin" --task "$first" --algorithm "$alg" --steps 200 --start-steps 50 --update-after 50 --eval-every 100 \
    --eval-episodes 1 --std softplus --time-limit terminal --critic sac-v1 --initial-log-alpha 1 \
    --checkpoint "$out/authors-$alg.ckpt" --checkpoint-every 60 --checkpoint-without-buffer \
    --quiet --csv "$out/authors-$alg.csv" || fail "authors' settings, $alg"
  [ "$(($(wc -l < "$out/authors-$alg.csv") - 1))" -eq 2 ] || fail "authors' settings rows, $alg"
done
echo "apac_smoke: the authors' settings ok"

# The authors' SUMO scenario (SUMO-RL's 2x2grid, docs/sumo-task.md): a 300-step run.
if grep -qx sumo-2x2 <<< "$tasks"; then
  start=$SECONDS
  "$bin" --task sumo-2x2 --sumo-scenario sumo-rl --algorithm ap-ac --steps 300 --start-steps 100 \
    --update-after 100 --eval-every 150 --eval-episodes 1 --seed 2 --quiet --csv "$out/sumo-rl.csv" ||
    fail "sumo-rl scenario exited $?"
  [ "$(($(wc -l < "$out/sumo-rl.csv") - 1))" -eq 2 ] || fail "sumo-rl scenario: evaluation rows"
  if grep -qiE "nan|inf" "$out/sumo-rl.csv"; then fail "sumo-rl scenario: non-finite numbers"; fi
  echo "apac_smoke: sumo-2x2 --sumo-scenario sumo-rl ok ($((SECONDS - start)) s): $(tail -1 "$out/sumo-rl.csv" | cut -d, -f1-5)"
fi

# A JSON config sets options; the command line wins.
printf '{"steps": 120, "eval-every": 60, "start-steps": 20, "update-after": 20, "eval-episodes": 1, "hidden": [16, 16]}\n' > "$out/config.json"
"$bin" --config "$out/config.json" --task "$src/models/figure1.json" --steps 180 --quiet --csv "$out/config.csv"
[ "$(tail -1 "$out/config.csv" | cut -d, -f1)" = 180 ] || fail "--steps on the command line did not win"
[ "$(($(wc -l < "$out/config.csv") - 1))" -eq 3 ] || fail "eval-every from the config not applied"
echo "apac_smoke: config ok"

expect2() {
  local what=$1; shift
  set +e
  "$@" > "$out/err.out" 2> "$out/err.txt"
  local rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2"
  [ "$(wc -l < "$out/err.txt")" -ge 1 ] || fail "$what: no message"
  echo "apac_smoke: $what -> 2: $(head -1 "$out/err.txt")"
}
# --persistence replaces the task's vector (App. F.2): c = (1,1) frees every factor at every step.
"$bin" --task "$src/models/figure1.json" --persistence 1,1 --steps 120 --eval-every 120 \
  --start-steps 20 --update-after 20 --eval-episodes 1 --quiet --csv "$out/c11.csv"
[ "$(($(wc -l < "$out/c11.csv") - 1))" -eq 1 ] || fail "--persistence 1,1 run"
echo "apac_smoke: --persistence ok"
expect2 "persistence of the wrong length" "$bin" --task "$src/models/figure1.json" --persistence 2,3,1 --quiet
expect2 "persistence 0" "$bin" --task "$src/models/figure1.json" --persistence 0,1 --quiet
expect2 "unknown task" "$bin" --task no-such-task --quiet
expect2 "unknown algorithm" "$bin" --task "$first" --algorithm ppo --quiet
expect2 "bad hidden" "$bin" --task "$first" --hidden 10,x --quiet
expect2 "unknown discrete policy" "$bin" --task "$first" --discrete-policy hard --quiet
expect2 "unknown entropy scope" "$bin" --task "$first" --entropy-scope some --quiet
expect2 "decision seconds off SUMO" "$bin" --task "$first" --decision-seconds 3 --quiet
expect2 "SUMO scenario off SUMO" "$bin" --task "$src/models/figure1.json" --sumo-scenario sumo-rl --quiet
if grep -qx sumo-2x2 <<< "$tasks"; then
  expect2 "unknown SUMO scenario" "$bin" --task sumo-2x2 --sumo-scenario sumo-rl-v2 --quiet
fi
expect2 "unknown std" "$bin" --task "$first" --std wide --quiet
expect2 "unknown time limit" "$bin" --task "$first" --time-limit sometimes --quiet
expect2 "sac-v1 for ap-ac" "$bin" --task "$first" --critic sac-v1 --quiet
expect2 "evaluate a non-policy" "$bin" --evaluate "$out/det1.csv" --task "$first" --quiet
expect2 "evaluate on another task" "$bin" --evaluate "$out/det1.policy" --task "$src/models/figure1.json" --quiet
printf 'not a checkpoint\n' > "$out/bad.ckpt"
set +e
"$bin" --task "$first" --steps 60 --start-steps 20 --eval-every 60 --eval-episodes 1 --quiet \
  --checkpoint "$out/bad.ckpt" --csv "$out/never.csv" 2> "$out/err.txt"
rc=$?
set -e
[ "$rc" -ne 0 ] && grep -q "bad.ckpt" "$out/err.txt" || fail "an unreadable checkpoint: exit $rc, $(cat "$out/err.txt")"
printf '{"steps": {"a": 1}}\n' > "$out/bad-config.json"
expect2 "bad config" "$bin" --config "$out/bad-config.json" --task "$first" --quiet
printf '{"format": "fa-mdp/1"}\n' > "$out/bad-model.json"
expect2 "bad model" "$bin" --task "$out/bad-model.json" --quiet
[ ! -e "$out/never.csv" ] || fail "a CSV was written on failure"
echo "apac_smoke: all ok"
