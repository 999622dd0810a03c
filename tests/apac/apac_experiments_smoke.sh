#!/usr/bin/env bash
# Smoke test of tools/apac-experiments.py on a tiny grid (Hopper, two methods, two seeds,
# 300 steps): the runs, the resume rule, the failure status, and the reports. The final table's
# mean ± s.e. is recomputed here from the run CSVs.
set -euo pipefail
bin=$1 src=$2 out=$3 py=${4:-python3}
# The kernels the grid pins for its runs, so that the direct runs below compare with them.
export OPENBLAS_CORETYPE=Haswell ATEN_CPU_CAPABILITY=avx2
rm -rf "$out" && mkdir -p "$out"
fail() { echo "apac_experiments_smoke: FAIL: $*" >&2; exit 1; }
grid() {
  "$py" "$src/tools/apac-experiments.py" --apac-train "$bin" --out "$out" \
    --tasks hopper --seeds 1,2 --steps 300 --eval-every 150 \
    --eval-episodes 1 --start-steps 100 --update-after 100 --jobs 2 "$@"
}

t0=$(date +%s.%N)
grid --methods ap-ac,sac-ap-env > "$out/first.log" 2>&1 || { cat "$out/first.log"; fail "grid exited $?"; }
elapsed=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {print b - a}')
for m in ap-ac sac-ap-env; do
  for s in 1 2; do
    csv="$out/runs/hopper-$m-s$s.csv"
    [ "$(tail -1 "$csv" | cut -d, -f1)" = 300 ] || fail "$csv does not end at step 300"
  done
done
for png in hopper.png hopper-train.png; do
  [ "$(head -c 4 "$out/$png" | tail -c 3)" = PNG ] || fail "$png is not a PNG"
done
[ "$(grep -c '^| ap-ac \|^| sac-ap-env ' "$out/hopper-final.md")" = 2 ] || fail "final table rows"
[ "$(grep -c ',300,' "$out/hopper-curves.csv")" = 2 ] || fail "curves at step 300"

# Mean and standard error of the two seeds' last returns, independently of the script.
expected=$(for s in 1 2; do tail -1 "$out/runs/hopper-ap-ac-s$s.csv" | cut -d, -f3; done |
  awk '{x[NR]=$1; t+=$1} END {m=t/2; v=((x[1]-m)^2+(x[2]-m)^2); printf "%.1f ± %.1f", m, sqrt(v/2)}')
grep -q "^| ap-ac | 2 | 300 | $expected |" "$out/hopper-final.md" ||
  fail "ap-ac final: expected '$expected' in $(grep '^| ap-ac' "$out/hopper-final.md")"
echo "apac_experiments_smoke: reports ok (ap-ac final $expected)"

# Each run's CPU seconds: positive, at most the grid's wall time (one thread each), and the
# table's steps per CPU second their mean rate.
for m in ap-ac sac-ap-env; do
  for s in 1 2; do
    cpu=$(cat "$out/runs/hopper-$m-s$s.cpu") || fail "no CPU time for hopper-$m-s$s"
    awk -v c="$cpu" -v e="$elapsed" 'BEGIN {exit !(c > 0 && c <= e)}' || fail "CPU time $cpu s outside (0, $elapsed]"
  done
done
rate=$(cat "$out"/runs/hopper-ap-ac-s{1,2}.cpu | awk '{t += 300 / $1} END {printf "%.0f", t / 2}')
grep -q "^| ap-ac | 2 | 300 | .* | $rate (2 runs) |$" "$out/hopper-final.md" ||
  fail "steps per CPU second: expected $rate in $(grep '^| ap-ac' "$out/hopper-final.md")"
echo "apac_experiments_smoke: CPU time ok (ap-ac $rate steps per CPU second)"

# AP-AC minus each baseline: the difference of the means, inside its bootstrap interval.
diff_expected=$(for m in ap-ac sac-ap-env; do for s in 1 2; do tail -1 "$out/runs/hopper-$m-s$s.csv" | cut -d, -f3; done; done |
  awk '{x[NR]=$1} END {printf "%.2f", (x[1]+x[2])/2 - (x[3]+x[4])/2}')
line=$(grep '^| AP-AC − sac-ap-env | ' "$out/hopper-final.md") || fail "no bootstrap row"
read -r d lo hi <<< "$(echo "$line" | sed 's/[][|,]/ /g' | awk '{print $4, $5, $6}')"
[ "$d" = "$diff_expected" ] || fail "difference $d, expected $diff_expected"
awk -v d="$d" -v lo="$lo" -v hi="$hi" 'BEGIN {exit !(lo <= d && d <= hi)}' || fail "CI [$lo, $hi] misses $d"
echo "apac_experiments_smoke: bootstrap ok (AP-AC - SAC-AP-Env $d in [$lo, $hi])"

# A second call skips the finished runs and leaves their CSVs as they were.
before=$(md5sum "$out"/runs/*.csv)
grid --methods ap-ac,sac-ap-env > "$out/second.log" 2>&1 || fail "resumed grid exited $?"
[ "$(grep -c ': skipped' "$out/second.log")" = 4 ] || fail "resume did not skip the 4 runs"
[ "$before" = "$(md5sum "$out"/runs/*.csv)" ] || fail "resume changed finished CSVs"
echo "apac_experiments_smoke: resume ok"

# A run that fails (unknown algorithm) makes the grid exit 1.
set +e
grid --methods no-such-method > "$out/bad.log" 2>&1
rc=$?
set -e
[ "$rc" = 1 ] || fail "a failed run gave exit status $rc, expected 1"
echo "apac_experiments_smoke: failure status ok"

# The paper variant runs only the methods it changes (AP-AC on a continuous task) and reports
# them against the fixed baselines.
grid --methods ap-ac,sac-ap-env --variants fixed,paper --paper-tasks hopper > "$out/paper.log" 2>&1 ||
  fail "paper variant exited $?"
[ "$(grep -c ': skipped' "$out/paper.log")" = 4 ] || fail "the fixed runs were not skipped"
[ "$(grep -c ': ok' "$out/paper.log")" = 2 ] || fail "expected 2 paper runs"
[ -e "$out/runs/hopper-paper-ap-ac-s2.csv" ] && [ ! -e "$out/runs/hopper-paper-sac-ap-env-s1.csv" ] ||
  fail "paper runs"
grep -q '^| sac-ap-env | 2 | 300 |' "$out/hopper-paper-final.md" || fail "paper report lacks the baseline"
# The table of the fixes: a row for AP-AC, which the variant changes, none for the shared baseline.
grep -q '^| hopper | ap-ac | .* | cannot be decided (2 seeds, fewer than 3) | ' "$out/REPORT.md" &&
  ! grep -q '^| hopper | sac-ap-env |' "$out/REPORT.md" || fail "fixed-minus-paper rows"
echo "apac_experiments_smoke: variants ok"

# The authors variant runs every method with the authors' settings (SAC v1 for the baselines),
# here with short start and evaluation settings after them (--extra comes last and wins).
grid --methods ap-ac,sac-ap-env --variants fixed,authors --authors-tasks hopper \
  --extra "--start-steps 100 --update-after 100 --eval-episodes 1" > "$out/authors.log" 2>&1 ||
  fail "authors variant exited $?: $(cat "$out/authors.log")"
[ "$(grep -c ': ok' "$out/authors.log")" = 4 ] || fail "expected 4 authors runs"
authors=$(sed -n "/^## The authors' settings: fixed variant minus authors variant/,\$p" "$out/REPORT.md")
echo "$authors" | grep -q '^| hopper | ap-ac | ' && echo "$authors" | grep -q '^| hopper | sac-ap-env | ' ||
  fail "no fixed-minus-authors rows: $authors"
[ -e "$out/runs/hopper-authors-ap-ac-s1.policy" ] || fail "no policy beside the run's CSV"
echo "apac_experiments_smoke: authors variant ok"

# --commit: each finished run's CSV, policy and CPU time in a commit of its own, in a scratch
# repository.
repo="$out/repo"
git init -q "$repo" && git -C "$repo" config user.email smoke@example.org &&
  git -C "$repo" config user.name smoke
"$py" "$src/tools/apac-experiments.py" --apac-train "$bin" --out "$repo/grid" --tasks hopper \
  --seeds 1,2 --steps 300 --eval-every 150 --eval-episodes 1 --start-steps 100 --update-after 100 \
  --methods sac --commit --nice 5 > "$out/commit.log" 2>&1 || fail "commit grid: $(cat "$out/commit.log")"
[ "$(git -C "$repo" rev-list --count HEAD)" = 2 ] || fail "expected 2 commits: $(git -C "$repo" log --stat)"
for c in HEAD HEAD~1; do
  files=$(git -C "$repo" show --name-only --format= "$c")
  s=$(echo "$files" | sed -n 's/.*hopper-sac-s\([12]\)\.csv$/\1/p')
  [ -n "$s" ] && [ "$(echo "$files" | sort | tr '\n' ' ')" = \
    "grid/runs/hopper-sac-s$s.cpu grid/runs/hopper-sac-s$s.csv grid/runs/hopper-sac-s$s.policy " ] ||
    fail "commit $c holds $files"
done
[ -z "$(git -C "$repo" ls-files | grep -v -E '\.(csv|policy|cpu)$')" ] || fail "more than the runs committed"
echo "apac_experiments_smoke: commit ok"

# A run interrupted after a checkpoint is resumed by the grid and ends as the uninterrupted run.
opts=(--task hopper --algorithm ap-ac --seed 3 --steps 1500 --eval-every 150 --eval-episodes 1
      --quiet --discrete-policy one-hot --entropy-scope free --start-steps 100 --update-after 100)
"$bin" "${opts[@]}" --csv "$out/whole.csv" --checkpoint "$out/whole.ckpt"
ckpt="$out/runs/hopper-ap-ac-s3.ckpt"
"$bin" "${opts[@]}" --csv "$out/runs/hopper-ap-ac-s3.csv" --checkpoint "$ckpt" &
pid=$!
for _ in $(seq 600); do [ -e "$ckpt" ] && break; sleep 0.05; done
kill -INT "$pid" 2> /dev/null || true
wait "$pid" || true
[ -e "$ckpt" ] || fail "no checkpoint written"
[ "$(tail -1 "$out/runs/hopper-ap-ac-s3.csv" | cut -d, -f1)" != 1500 ] || fail "the run ended before the interrupt"
"$py" "$src/tools/apac-experiments.py" --apac-train "$bin" --out "$out" --tasks hopper --seeds 3 \
  --steps 1500 --eval-every 150 --eval-episodes 1 --start-steps 100 --update-after 100 --methods ap-ac \
  > "$out/resume.log" 2>&1 || fail "resumed grid exited $?"
grep -q 'ok (resumed)' "$out/resume.log" || fail "the run did not resume: $(cat "$out/resume.log")"
[ ! -e "$out/runs/hopper-ap-ac-s3.cpu" ] || fail "a run begun outside the grid has a CPU time"
[ ! -e "$ckpt" ] || fail "the finished run's checkpoint was left"
diff <(cut -d, -f1-9,11- "$out/whole.csv") <(cut -d, -f1-9,11- "$out/runs/hopper-ap-ac-s3.csv") ||
  fail "the resumed run differs from the uninterrupted one"
echo "apac_experiments_smoke: checkpoint resume ok ($(($(wc -l < "$out/whole.csv") - 1)) evaluations equal)"
