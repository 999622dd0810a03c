#!/usr/bin/env python3
"""Re-runs every shell transcript of the documentation and compares its output.

A transcript is a fenced block whose first line starts with "$ ": each "$ " line is a command,
the lines up to the next one are its expected output (stdout and stderr together). Commands run
without a shell (a `build/bin/X` word names the build's tool X, also after `mpirun -n N`), from a fresh scratch folder per block in which `models` and `tests` link to the
source tree, so a block's later commands see the files its earlier ones wrote. A line holding only `...` stands for any number of output lines.
The exit status must be 0, or non-zero when the expected output has an `error:` line.

Fields that differ from run to run are masked, on both sides, by the narrow patterns in MASKS
and by the column rules for the --compare table; everything else must match exactly.

usage: check-transcripts.py --bin BUILD/bin --source SRC --scratch DIR [--only NAME] FILE...
"""
import argparse
import difflib
import os
import re
import shlex
import shutil
import subprocess
import sys

# (pattern, replacement): wall times, thread counts, throughput.
MASKS = [
    (re.compile(r"\b\d+(\.\d+)? s\b"), "<seconds> s"),  # "0.001 s", "73.4 s"
    (re.compile(r"\b\d+ thread\(s\)"), "<n> thread(s)"),  # the machine's core count
    (re.compile(r"\(\d+ steps/s\)"), "(<rate> steps/s)"),  # apac-train's speed
    # apac-train's deep-RL returns: libtorch's kernels differ by CPU, so the learning curve
    # does too; the schedule of evaluations and the line format are still compared.
    (re.compile(r"^(eval at \d+: return )-?\d+\.\d+ ± \d+\.\d+ \(discounted -?\d+\.\d+\)$"),
     r"\1<return> ± <s.e.> (discounted <return>)"),
]
# The --compare table (discounted or a property's): its last two columns are seconds and peak memory.
COMPARE_HEADER = re.compile(r"^method\s+(objective|result)\s.*\btime s\s+peak MiB\s*$")


def mask(lines):
    out, in_compare = [], False
    for line in lines:
        line = line.rstrip()
        if COMPARE_HEADER.match(line):
            in_compare = True
            out.append(" ".join(line.split()))
            continue
        if in_compare:
            cells = line.split()
            if len(cells) >= 3 and not line.startswith("$"):
                out.append(" ".join(cells[:-2] + ["<seconds>", "<MiB>"]))
                continue
            in_compare = False
        for pattern, repl in MASKS:
            line = pattern.sub(repl, line)
        out.append(line)
    return out


def blocks(path):
    """Yields (first line number, [(command, expected lines)]) for each transcript block."""
    with open(path, encoding="utf-8") as f:
        text = f.read().splitlines()
    i = 0
    while i < len(text):
        if text[i].startswith("```"):
            j = i + 1
            while j < len(text) and not text[j].startswith("```"):
                j += 1
            body = text[i + 1:j]
            if body and body[0].startswith("$ "):
                steps = []
                for line in body:
                    if line.startswith("$ "):
                        steps.append((line[2:], []))
                    else:
                        steps[-1][1].append(line)
                yield i + 2, steps
            i = j + 1
        else:
            i += 1


def matches(expected, actual):
    """Line-by-line match where an expected `...` line absorbs any run of actual lines."""
    def go(e, a):
        if e == len(expected):
            return a == len(actual)
        if expected[e] == "...":
            return any(go(e + 1, k) for k in range(a, len(actual) + 1))
        return a < len(actual) and expected[e] == actual[a] and go(e + 1, a + 1)
    return go(0, 0)


def run_block(args, doc, line, steps):
    name = f"{os.path.relpath(doc, args.source)}:{line}"
    scratch = os.path.join(args.scratch, re.sub(r"[^A-Za-z0-9]+", "_", name))
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    for entry in ("models", "tests"):
        os.symlink(os.path.join(args.source, entry), os.path.join(scratch, entry))
    failures = 0
    for command, expected in steps:
        argv = [os.path.join(args.bin, a[len("build/bin/"):]) if a.startswith("build/bin/") else a
                for a in shlex.split(command)]
        try:
            p = subprocess.run(argv, cwd=scratch, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               stdin=subprocess.DEVNULL, timeout=args.timeout)
            output, status = p.stdout.decode("utf-8", "replace").splitlines(), p.returncode
        except (OSError, subprocess.TimeoutExpired) as e:
            output, status = [f"<could not run: {e}>"], None
        want, got = mask(expected), mask(output)
        wants_error = any(l.startswith("error:") for l in expected)
        status_ok = status is not None and ((status != 0) if wants_error else (status == 0))
        if matches(want, got) and status_ok:
            print(f"ok    {name}: $ {command}")
            continue
        failures += 1
        print(f"FAIL  {name}: $ {command} (exit status {status}, expected "
              f"{'non-zero' if wants_error else '0'})")
        for d in difflib.unified_diff(want, got, "documented", "actual", lineterm="", n=2):
            print("      " + d)
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--scratch", required=True)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--only", help="run only blocks whose first command contains this text")
    ap.add_argument("files", nargs="+")
    args = ap.parse_args()
    args.bin, args.source = os.path.abspath(args.bin), os.path.abspath(args.source)
    failures = count = 0
    for doc in args.files:
        for line, steps in blocks(doc):
            if args.only and args.only not in steps[0][0]:
                continue
            count += 1
            failures += run_block(args, os.path.abspath(doc), line, steps)
    print(f"{count} transcript block(s), {failures} failing command(s)")
    return 1 if failures or count == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
