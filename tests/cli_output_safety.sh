#!/usr/bin/env bash
# Output safety and hostile inputs (docs/reliability.md, "Output files"): a write never
# replaces the node the user named with a node of another type, lost output is an error,
# every wait ends on a signal. FIFOs, device nodes and links are made in a scratch directory
# only; no test points at /dev.
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
type_is() {  # type_is NAME PATH TYPE (as stat %F prints it)
  local got; got=$(stat -c %F "$2" 2>/dev/null)
  [ "$got" = "$3" ] && ok || bad "$1: $2 is '$got', expected '$3'"
}
no_temps() {  # no_temps NAME DIR: no temporary file left behind
  if ls -A "$2" | grep -q 'apsolve-tmp'; then bad "$1: left $(ls -A "$2" | grep apsolve-tmp)"; else ok; fi
}
m="$src/models/figure1.json"
"$bin/apsolve" "$m" -q -o "$tmp/ref.json" || bad "reference solve"
d="$tmp/nodes"; mkdir "$d"

# FIFO: written in place; the reader gets the whole solution, the FIFO stays a FIFO.
mkfifo "$d/f.json"
cat "$d/f.json" >"$tmp/read.json" & reader=$!
check "-o FIFO" 0 "$bin/apsolve" "$m" -q -o "$d/f.json"
wait "$reader"
type_is "FIFO kept" "$d/f.json" "fifo"
contains "FIFO reader got the solution" "$tmp/read.json" '"format": "ap-solution/1"'
[ "$(grep -c . "$tmp/read.json")" -eq "$(grep -c . "$tmp/ref.json")" ] && ok || bad "FIFO reader got a partial solution"

# A FIFO nobody reads: the wait for a reader ends on SIGTERM with 143. The signal goes once
# the open waits for a reader (the kernel's wait_for_partner in /proc/PID/wchan).
mkfifo "$d/unread.json"
"$bin/apsolve" "$m" -q -o "$d/unread.json" 2>"$tmp/err" & pid=$!
wait_caught "$pid" 15
while kill -0 "$pid" 2>/dev/null && [ "$(cat "/proc/$pid/wchan" 2>/dev/null)" != wait_for_partner ]; do sleep 0.02; done
kill -TERM "$pid"; wait "$pid"; got=$?
[ "$got" -eq 143 ] && ok || bad "SIGTERM while waiting for a FIFO reader: exit $got"

# Character devices (clones of null and full made here): written in place, never replaced;
# a full device is exit 3, for -o and for stdout alike.
mknod "$d/null" c 1 3 && mknod "$d/full" c 1 7 || bad "mknod"
check "-o null device" 0 "$bin/apsolve" "$m" -q -o "$d/null"
type_is "null device kept" "$d/null" "character special file"
check "-o full device" 3 "$bin/apsolve" "$m" -q -o "$d/full"
contains "full device named" "$tmp/err" "$d/full: No space left on device"
type_is "full device kept" "$d/full" "character special file"
"$bin/apsolve" "$m" -o - >"$d/full" 2>"$tmp/err"; got=$?
[ "$got" -eq 3 ] && ok || bad "-o - on a full stdout: exit $got"
contains "full stdout reported" "$tmp/err" "standard output: No space left on device"
"$bin/apsolve" "$m" >"$d/full" 2>"$tmp/err"; got=$?
[ "$got" -eq 3 ] && ok || bad "summary on a full stdout: exit $got"
"$bin/apsolve" evaluate "$m" "$tmp/ref.json" >"$d/full" 2>/dev/null; got=$?
[ "$got" -eq 3 ] && ok || bad "evaluate on a full stdout: exit $got"
# A block device is refused, not opened and not replaced (loop0's numbers; never opened).
mknod "$d/blk" b 7 0
check "-o block device" 3 "$bin/apsolve" "$m" -q -o "$d/blk"
type_is "block device kept" "$d/blk" "block special file"
check "-o directory" 3 "$bin/apsolve" "$m" -q -o "$d"
contains "directory named" "$tmp/err" "is a directory"

# Links: followed, the target replaced, the link kept; a link to a descriptor path (what
# /dev/stdout is) writes to that descriptor.
echo old >"$d/target.json"; ln -s target.json "$d/link.json"
check "-o symlink" 0 "$bin/apsolve" "$m" -q -o "$d/link.json"
type_is "symlink kept" "$d/link.json" "symbolic link"
contains "symlink target written" "$d/target.json" '"format": "ap-solution/1"'
ln -s /proc/self/fd/1 "$d/stdout-link"
check "-o link to /proc/self/fd/1" 0 "$bin/apsolve" "$m" -q -o "$d/stdout-link"
contains "descriptor link wrote stdout" "$tmp/out" '"format": "ap-solution/1"'
type_is "descriptor link kept" "$d/stdout-link" "symbolic link"
# bash's process substitution hands over /dev/fd/63.
"$bin/apsolve" "$m" -q -o >(cat >"$tmp/subst.json") 2>"$tmp/err"; got=$?
wait $!  # the substitution's cat, which may still be writing
[ "$got" -eq 0 ] && ok || { bad "-o >(...): exit $got"; cat "$tmp/err"; }
contains "process substitution received" "$tmp/subst.json" '"format": "ap-solution/1"'

# Mode and permissions of an existing target are kept.
echo old >"$d/private.json"; chmod 600 "$d/private.json"
check "-o 0600 file" 0 "$bin/apsolve" "$m" -q -o "$d/private.json"
[ "$(stat -c %a "$d/private.json")" = 600 ] && ok || bad "mode 0600 became $(stat -c %a "$d/private.json")"
no_temps "after the writes" "$d"

# Another user may not replace a file it could not write, nor, in a sticky directory, one it
# does not own (the binary is copied so that the user can run it).
if command -v setpriv >/dev/null; then
  chmod o+x "$tmp"; u="$tmp/users"; mkdir "$u"; chmod 777 "$u"; cp "$bin/apsolve" "$m" "$u/"; chmod 644 "$u/figure1.json"
  echo keep >"$u/ro.json"; chmod 444 "$u/ro.json"
  check "another user and a 0444 file" 3 setpriv --reuid=65534 --regid=65534 --clear-groups "$u/apsolve" "$u/figure1.json" -q -o "$u/ro.json"
  chmod 1777 "$u"; echo keep >"$u/rw.json"; chmod 666 "$u/rw.json"
  check "another user's file in a sticky directory" 3 setpriv --reuid=65534 --regid=65534 --clear-groups "$u/apsolve" "$u/figure1.json" -q -o "$u/rw.json"
  [ "$(cat "$u/ro.json" "$u/rw.json")" = "$(printf 'keep\nkeep')" ] && ok || bad "another user replaced a file"
  [ "$(stat -c %U "$u/ro.json")" = root ] && ok || bad "the 0444 file changed owner"
fi

# A 255-byte name (the longest a file system allows) works.
long=$(printf 'x%.0s' $(seq 250)).json
check "255-byte name" 0 "$bin/apsolve" "$m" -q -o "$d/$long"
[ -s "$d/$long" ] && ok || bad "255-byte name not written"

# Stale temporaries of a dead writer (SIGKILL) are recognised and removed; a live one is kept.
touch "$d/.s.json.apsolve-tmp.4194305.0" "$d/.s.json.apsolve-tmp.$$.0"
check "-o beside a stale temporary" 0 "$bin/apsolve" "$m" -q -o "$d/s.json"
[ ! -e "$d/.s.json.apsolve-tmp.4194305.0" ] && ok || bad "stale temporary kept"
[ -e "$d/.s.json.apsolve-tmp.$$.0" ] && ok || bad "a live writer's temporary removed"
rm -f "$d/.s.json.apsolve-tmp.$$.0"

# Clashing outputs and overwriting an input: exit 2, nothing touched (--force allows the latter).
check "empty -o" 2 "$bin/apsolve" "$m" -o ""
check "-o and --dot one file" 2 "$bin/apsolve" "$m" -q -o "$d/x.json" --dot "$d/x.json"
check "-o is --dot's PNG" 2 "$bin/apsolve" "$m" -q -o "$d/g.dot.png" --dot "$d/g.dot"
[ ! -e "$d/x.json" ] && [ ! -e "$d/g.dot" ] && ok || bad "clashing outputs wrote something"
check "-o - and --dot -" 2 "$bin/apsolve" "$m" -q -o - --dot -
cp "$m" "$d/m.json"; cp "$tmp/ref.json" "$d/s-in.json"
check "-o onto the model" 2 "$bin/apsolve" "$d/m.json" -q -o "$d/m.json"
check "--dot onto the model" 2 "$bin/apsolve" "$d/m.json" -q --dot "$d/m.json"
ln -s m.json "$d/m-link.json"
check "-o onto the model through a link" 2 "$bin/apsolve" "$d/m.json" -q -o "$d/m-link.json"
check "evaluate -o onto the model" 2 "$bin/apsolve" evaluate "$d/m.json" "$d/s-in.json" -o "$d/m.json"
check "evaluate -o onto the solution" 2 "$bin/apsolve" evaluate "$d/m.json" "$d/s-in.json" -o "$d/s-in.json"
cmp -s "$m" "$d/m.json" && ok || bad "the model was changed"
check "--force overwrites the solution" 0 "$bin/apsolve" evaluate "$d/m.json" "$d/s-in.json" -q --force -o "$d/s-in.json"
contains "evaluated in place" "$d/s-in.json" '"evaluated_from"'

# --dot -: DOT on stdout, no PNG, no summary.
(cd "$d" && "$bin/apsolve" "$m" --dot - >"$tmp/dot.out" 2>"$tmp/err"); got=$?
[ "$got" -eq 0 ] && ok || bad "--dot -: exit $got"
contains "--dot - is DOT" "$tmp/dot.out" "digraph"
grep -q "^objective" "$tmp/dot.out" && bad "--dot - mixed the summary into the DOT" || ok
[ ! -e "$d/-.png" ] && [ ! -e "$d/-" ] && ok || bad "--dot - wrote a file"

# Graphviz: its own error reported (exit 3, no PNG), a graph too large gets only the DOT file,
# and SIGTERM stops a render that does not finish. A stand-in `dot` plays each part.
fake="$tmp/fakebin"; mkdir "$fake"
printf '#!/bin/sh\ncat >/dev/null\necho "Error: layout failed: out of sheets" >&2\nexit 1\n' >"$fake/dot"; chmod +x "$fake/dot"
PATH="$fake:$PATH" check "dot fails" 3 "$bin/apsolve" "$m" -q --dot "$d/fail.dot"
contains "dot's own error reported" "$tmp/err" "out of sheets"
[ -s "$d/fail.dot" ] && [ ! -e "$d/fail.dot.png" ] && ok || bad "dot failure: DOT missing or a PNG written"
no_temps "after dot failed" "$d"
printf '#!/bin/sh\necho $$ >"%s"\nexec sleep 600\n' "$tmp/dot.pid" >"$fake/dot"; chmod +x "$fake/dot"
PATH="$fake:$PATH" "$bin/apsolve" "$m" -q --dot "$d/hang.dot" 2>"$tmp/err" & pid=$!
for _ in $(seq 50); do [ -s "$tmp/dot.pid" ] && break; sleep 0.1; done
wait_caught "$pid" 15; kill -TERM "$pid"; wait "$pid"; got=$?
[ "$got" -eq 143 ] && ok || bad "SIGTERM during rendering: exit $got"
sleep 0.2
if [ -s "$tmp/dot.pid" ] && kill -0 "$(cat "$tmp/dot.pid")" 2>/dev/null; then bad "dot still running"; kill "$(cat "$tmp/dot.pid")"; else ok; fi
[ ! -e "$d/hang.dot.png" ] && ok || bad "interrupted render wrote a PNG"
no_temps "after the interrupted render" "$d"
"$bin/apgen" random --states 2000 --sizes 2,3,4 --persistence 1,2,3 --successors 4 --seed 7 -q -o "$tmp/r2k.json"
# The stand-in `dot` still hangs: it must not be started (it would leave its pid).
rm -f "$tmp/dot.pid"
PATH="$fake:$PATH" check "large graph" 0 "$bin/apsolve" "$tmp/r2k.json" --dot "$d/big.dot"
[ ! -e "$tmp/dot.pid" ] && ok || bad "large graph: dot was started"
contains "large graph: DOT only" "$tmp/out" "no PNG: .* of DOT is over the"
[ -s "$d/big.dot" ] && [ ! -e "$d/big.dot.png" ] && ok || bad "large graph: DOT missing or a PNG written"
if command -v dot >/dev/null; then
  # The PNG is written like every output: onto a full device (through a link) it is exit 3.
  ln -s full "$d/onfull.dot.png"
  check "PNG onto a full device" 3 "$bin/apsolve" "$m" -q --dot "$d/onfull.dot"
  contains "PNG failure named" "$tmp/err" "onfull.dot.png: No space left on device"
  type_is "full device behind the PNG kept" "$d/full" "character special file"
fi
env PATH=/nonexistent "$bin/apsolve" "$m" --dot "$d/nodot.dot" >"$tmp/out" 2>&1
contains "dot missing" "$tmp/out" "Graphviz \`dot\` not found"

# Waits for input end on SIGTERM / SIGINT.
mkfifo "$d/in.json"
start=$(date +%s)
timeout --preserve-status -s TERM 1 "$bin/apsolve" "$d/in.json" 2>"$tmp/err"; got=$?
[ "$got" -eq 143 ] && ok || bad "SIGTERM while waiting on a FIFO: exit $got"
# stdin: a FIFO whose writer (this shell, fd 7) never writes
mkfifo "$d/stdin"; exec 7<>"$d/stdin"
timeout --preserve-status -s INT 1 "$bin/apsolve" - <"$d/stdin" 2>"$tmp/err"; got=$?
exec 7>&-
[ "$got" -eq 130 ] && ok || bad "SIGINT while waiting on stdin: exit $got"
[ $(( $(date +%s) - start )) -lt 5 ] && ok || bad "the waits took $(( $(date +%s) - start )) s"

# Hostile inputs: an endless device, data after the document, a huge sparse file. The model
# loader streams (nothing of the text is held), so a NUL byte ends them at once; documents
# read whole (solutions) are refused from their size or against the limit.
mknod "$d/zero.json" c 1 5
check "endless device" 2 "$bin/apsolve" "$d/zero.json" --memory-limit 100M
contains "endless device refused" "$tmp/err" "the text ends at a NUL byte at offset 0"
{ cat "$m"; printf '\0xyz'; } >"$d/nul.json"
check "NUL after the document" 2 "$bin/apsolve" "$d/nul.json"
contains "NUL reported" "$tmp/err" "data after the document"
cp "$m" "$d/sparse.json"; truncate -s 2G "$d/sparse.json"
start=$(date +%s)
check "2 GiB file over the limit" 2 "$bin/apsolve" "$d/sparse.json" --memory-limit 100M
contains "sparse tail refused" "$tmp/err" "data after the document"
[ $(( $(date +%s) - start )) -lt 3 ] && ok || bad "the 2 GiB file was read"
cp "$tmp/ref.json" "$d/sparse-sol.json"; truncate -s 2G "$d/sparse-sol.json"
check "2 GiB solution over the limit" 2 "$bin/apsolve" evaluate "$m" "$d/sparse-sol.json" --memory-limit 100M
contains "solution refused from its size" "$tmp/err" "2.00 GiB on disk"
truncate -s 64M "$d/sparse.json"
check "64 MiB sparse file" 2 "$bin/apsolve" "$d/sparse.json"
contains "sparse tail reported" "$tmp/err" "data after the document"
{ cat "$tmp/ref.json"; head -c 2000000 /dev/zero | tr '\0' ' '; } >"$d/padded.json"
check "solution read against the limit" 2 "$bin/apsolve" evaluate "$m" "$d/padded.json" --memory-limit 1M
contains "the solution is named" "$tmp/err" "padded.json"

# Writing a solution counts against the limit (the sort of the state names and a 1 MiB buffer):
# under 1 MiB it is refused before anything is written.
check "solution write against the limit" 2 "$bin/apsolve" "$m" -q -o "$d/limited.cbor" --memory-limit 1M
contains "writing refused" "$tmp/err" "writing the solution to"
[ ! -e "$d/limited.cbor" ] && ok || bad "a refused solution was written"
# L = 988,027 (persistences 997, 991) solves in about 135 MB; every encoding is streamed a
# phase at a time within 400 MB (as a tree with its encoding it took 1.16 GB).
printf '{"format": "fa-mdp/1", "discount": 0.9, "states": ["s"], "factors": [{"name": "x", "values": ["0", "1"], "persistence": 997}, {"name": "y", "values": ["0", "1"], "persistence": 991}], "transitions": [{"state": "s", "action": "*", "next": {"s": 1.0}, "reward": 1.0}]}' >"$d/bigL.json"
for e in json cbor msgpack; do
  check "large solution streamed within the limit ($e)" 0 "$bin/apsolve" "$d/bigL.json" -q -o "$d/bigL-sol.$e" --memory-limit 400M
  [ "$(grep -ao fixed_factors "$d/bigL-sol.$e" | wc -l)" -eq 988027 ] && ok || bad "the streamed $e solution lacks phases"
  rm -f "$d/bigL-sol.$e"
done

# A write cut off past its first chunk (a file size limit: EFBIG) is exit 3 and leaves neither
# the file nor a temporary, in every encoding; so is a CBOR solution onto a full device.
"$bin/apgen" random --states 100000 --sizes 2,2 --persistence 1,2 --successors 3 -o "$d/r1e5.fab" || bad "apgen r1e5"
mkdir "$d/capped"
for e in json cbor msgpack; do
  (trap '' XFSZ; ulimit -f 1024; exec "$bin/apsolve" "$d/r1e5.fab" -q -o "$d/capped/sol.$e") 2>"$tmp/err"; got=$?
  [ "$got" -eq 3 ] && ok || bad "$e solution over the file size limit: exit $got"
  contains "$e: the cut-off write named" "$tmp/err" "sol.$e: File too large"
done
[ -z "$(ls -A "$d/capped")" ] && ok || bad "a cut-off write left $(ls -A "$d/capped")"
ln -s full "$d/onfull.cbor"
check "CBOR solution onto a full device" 3 "$bin/apsolve" "$m" -q -o "$d/onfull.cbor"
contains "CBOR failure named" "$tmp/err" "onfull.cbor: No space left on device"
type_is "full device behind the CBOR kept" "$d/full" "character special file"

# Rewards of +-1e308: at discount 0.95 the values would overflow (refused at load, exit 2);
# at discount 0 they are the rewards themselves, certified to 16 digits (a bound of 8.9e292,
# so the tolerance is set above it; 1e-8 is "below certifiable precision", exit 1).
for g in 0.95 0; do
  printf '{"format": "fa-mdp/1", "discount": %s, "states": ["a", "b"], "factors": [{"name": "x", "values": ["0", "1"], "persistence": 1}], "initial": {"a": 1.0}, "transitions": [{"state": "a", "action": [0], "next": {"a": 1.0}, "reward": 1e308}, {"state": "a", "action": "*", "next": {"b": 1.0}, "reward": -1e308}, {"state": "b", "action": "*", "next": {"b": 1.0}, "reward": -1e308}]}' "$g" >"$d/huge-$g.json"
done
check "rewards 1e308 at 0.95" 2 "$bin/apsolve" "$d/huge-0.95.json"
contains "overflow named" "$tmp/err" "would make the values overflow"
check "rewards 1e308 at 0" 0 "$bin/apsolve" "$d/huge-0.json" -q --tolerance 1e295 -o "$d/huge-sol.json"
contains "objective 1e308" "$d/huge-sol.json" '"objective": 1e+308'

# Numeric options: NaN, negatives, overflow and absurd thread counts are exit 2.
for bad_option in "--tolerance nan" "--tolerance inf" "--tolerance -1" "--max-iterations -1" \
                  "--max-iterations 18446744073709551616" "--seed -1" "--show -1" "--threads 100000" \
                  "--threads -1" "--max-sweeps 0"; do
  # shellcheck disable=SC2086
  check "$bad_option" 2 "$bin/apsolve" "$m" $bad_option
done
check "simulate --episodes -1" 2 "$bin/apsolve" simulate "$m" "$tmp/ref.json" --episodes -1
check "simulate --seed -1" 2 "$bin/apsolve" simulate "$m" "$tmp/ref.json" --seed -1
check "apgen --seed -1" 2 "$bin/apgen" random --seed -1 -o "$d/never.json"
check "apgen -o ''" 2 "$bin/apgen" figure1 -o ""
[ ! -e "$d/never.json" ] && ok || bad "apgen wrote a model for a bad seed"

# evaluate: -q accepted, help describes evaluate.
check "evaluate -q" 0 "$bin/apsolve" evaluate "$m" "$tmp/ref.json" -q
[ ! -s "$tmp/out" ] && ok || bad "evaluate -q printed"
check "evaluate --help" 0 "$bin/apsolve" evaluate --help
grep -q -- "--seed" "$tmp/out" && bad "evaluate's help lists --seed" || ok
contains "evaluate's tolerance bounds V^pi" "$tmp/out" "V^pi"

# SIGHUP and SIGINT during a solve that writes: 129/130, nothing written, no temporary. The
# signal goes once the endless solve shows its progress line and has its handler (/proc).
python3 "$src/tests/endless_model.py" "$tmp/long.json"
for sig in HUP INT; do
  want=129; [ "$sig" = INT ] && want=130
  mkdir "$tmp/w$sig"
  : >"$tmp/err"
  "$bin/apsolve" "$tmp/long.json" --method ap-vi --tolerance 1e-6 --max-iterations 1000000000000000 --progress \
    -o "$tmp/w$sig/out.json" 2>"$tmp/err" & pid=$!
  wait_text "$pid" "$tmp/err" "ap-vi: iteration "; wait_caught "$pid" "$(kill -l "$sig")"
  kill -"$sig" "$pid"; wait "$pid"; got=$?
  contains "SIG$sig: progress shown" "$tmp/err" "ap-vi: iteration [0-9]* sweeps"
  [ "$got" -eq "$want" ] && ok || bad "SIG$sig: exit $got, expected $want"
  [ -z "$(ls -A "$tmp/w$sig")" ] && ok || bad "SIG$sig left $(ls -A "$tmp/w$sig")"
done

finish
