#!/usr/bin/env python3
"""Source-level mutation testing of apsolve (proofs-check/README.md, "Mutation testing").

Each mutant in mutants.txt is a one-line fault in the library's sources. The script copies the
source tree into a scratch directory (never touching the tree it was started from), builds it
once, then for each mutant: applies the fault to the scratch copy, rebuilds incrementally,
runs proofs-check and, if that passes, the doctest suite, and restores the file. A mutant is
caught when a check fails (exit status != 0, a crash or a timeout). Exit status: 0 every
mutant caught (or declared equivalent), 1 a survivor, 2 a usage error or a stale mutant (its
line is no longer in the source), 3 the unmutated tree does not build or does not pass.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
KEYS = ("name", "area", "file", "find", "replace", "fault", "equivalent")


def parse_mutants(path):
    """Blocks of `key: value` lines separated by blank lines; `#` starts a comment line."""
    mutants, cur = [], {}
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for number, line in enumerate(lines + [""], 1):
        if line.startswith("#"):
            continue
        if not line.strip():
            if cur:
                missing = [k for k in KEYS[:6] if k not in cur]
                if missing:
                    sys.exit(f"{path}:{number}: mutant {cur.get('name', '?')} lacks {', '.join(missing)}")
                mutants.append(cur)
            cur = {}
            continue
        key, sep, value = line.partition(": ")
        if not sep or key not in KEYS:
            sys.exit(f"{path}:{number}: expected one of {', '.join(KEYS)} followed by ': '")
        cur[key] = value
    names = [m["name"] for m in mutants]
    if len(set(names)) != len(names):
        sys.exit(f"{path}: mutant names must be unique")
    return mutants


def source_files(root):
    """The tree's files: git's tracked and untracked-not-ignored ones, else all but build*/."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-co", "--exclude-standard", "-z"],
                             check=True, capture_output=True).stdout.decode()
        return [p for p in out.split("\0") if p and os.path.isfile(os.path.join(root, p))]
    except (subprocess.CalledProcessError, FileNotFoundError):
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if not x.startswith("build") and x != ".git"]
            files += [os.path.relpath(os.path.join(d, n), root) for n in names]
        return files


def sync_tree(src, dst):
    """Copy changed files only, so that the scratch build stays incremental."""
    for rel in source_files(src):
        a, b = os.path.join(src, rel), os.path.join(dst, rel)
        with open(a, "rb") as f:
            data = f.read()
        if os.path.exists(b):
            with open(b, "rb") as f:
                if f.read() == data:
                    continue
        os.makedirs(os.path.dirname(b), exist_ok=True)
        with open(b, "wb") as f:
            f.write(data)
        shutil.copymode(a, b)


def run(cmd, log, timeout, cwd=None):
    """Runs cmd under nice, appending its output to log; returns (status, seconds, output)."""
    t0 = time.time()
    try:
        p = subprocess.run(["nice", "-n", "10"] + cmd, cwd=cwd, capture_output=True, text=True,
                           timeout=timeout, errors="replace")
        status, out = p.returncode, p.stdout + p.stderr
    except subprocess.TimeoutExpired as e:
        status = "timeout"
        out = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
    with open(log, "a", encoding="utf-8") as f:
        f.write(f"$ {' '.join(cmd)}\n{out}\n[status {status}]\n")
    return status, time.time() - t0, out


def caught_by_proofs_check(out):
    """Property names whose row in proofs-check's table has violations."""
    names = []
    for line in out.splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) == 5 and cells[3].isdigit() and int(cells[3]) > 0:
            names.append(cells[0])
    return names


def failed_test_cases(out):
    """doctest prints a block per test case with output; only blocks with an error count."""
    names = []
    for block in re.split(r"^={20,}$", out, flags=re.M):
        m = re.search(r"^TEST CASE:\s+(.*)$", block, re.M)
        if m and re.search(r": (FATAL )?ERROR:|TEST CASE FAILED|SIG[A-Z]+|exception", block):
            if m.group(1).strip() not in names:
                names.append(m.group(1).strip())
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--source", default=os.path.dirname(os.path.dirname(HERE)),
                    help="tree to copy (default: this script's tree)")
    ap.add_argument("--scratch", default=None, help="scratch directory (default: SOURCE/build/mutation)")
    ap.add_argument("--mutants", default=os.path.join(HERE, "mutants.txt"))
    ap.add_argument("--only", default="", help="comma-separated mutant names")
    ap.add_argument("--models", type=int, default=12, help="proofs-check --models")
    ap.add_argument("--seed", type=int, default=1, help="proofs-check --seed")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=300, help="seconds per check run")
    ap.add_argument("--table", default=None, help="write the Markdown table here too")
    ap.add_argument("--proofs-check-only", action="store_true",
                    help="skip the doctest stage (and its build): for mutants proofs-check catches")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    args = ap.parse_args()

    # A SIGTERM (ctest's timeout) unwinds like an exception, so the mutated file is restored.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    mutants = parse_mutants(args.mutants)
    if args.list:
        for m in mutants:
            print(f"{m['name']:28} {m['area']:14} {m['fault']}")
        return 0
    if args.only:
        wanted = args.only.split(",")
        unknown = [w for w in wanted if w not in {m["name"] for m in mutants}]
        if unknown:
            print(f"mutation: unknown mutant(s): {', '.join(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m["name"] in wanted]

    source = os.path.abspath(args.source)
    scratch = os.path.abspath(args.scratch or os.path.join(source, "build", "mutation"))
    tree, build = os.path.join(scratch, "tree"), os.path.join(scratch, "tree", "build")
    log = os.path.join(scratch, "mutation.log")
    os.makedirs(tree, exist_ok=True)
    open(log, "w").close()
    sync_tree(source, tree)

    # Every mutant's line must be in the source exactly once, before anything is built.
    for m in mutants:
        path = os.path.join(tree, m["file"])
        text = open(path, encoding="utf-8").read() if os.path.exists(path) else ""
        if text.count(m["find"]) != 1:
            print(f"mutation: stale mutant {m['name']}: {m['file']} holds its line "
                  f"{text.count(m['find'])} times, expected once", file=sys.stderr)
            return 2

    # Same flags as the developer build and a common CCACHE_BASEDIR: unmutated files hit the cache.
    os.environ.setdefault("CCACHE_BASEDIR", os.path.dirname(source))
    env_cc = ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"] if shutil.which("ccache") else []
    if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
        st, _, out = run(["cmake", "-S", tree, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                          "-DAPSOLVE_WITH_APAC=OFF", "-DAPSOLVE_BUILD_TESTS=ON",
                          "-DAPSOLVE_WARNINGS_AS_ERRORS=ON",
                          "-DAPSOLVE_BUILD_TOOLS=ON", "-DAPSOLVE_BUILD_PROOFS_CHECK=ON"] + env_cc,
                         log, 600)
        if st != 0:
            print(out[-3000:], file=sys.stderr)
            return 3
    pc = os.path.join(build, "bin", "proofs-check")
    tests = os.path.join(build, "tests", "apsolve_tests")
    pc_cmd = [pc, "--models", str(args.models), "--seed", str(args.seed)]

    def build_targets(targets):
        return run(["cmake", "--build", build, "-j", str(args.jobs), "--target"] + targets, log, 3600)

    def check():
        """(verdict, detail): run proofs-check, then the doctest suite if it passed."""
        st, _, out = build_targets(["proofs_check"])
        if st != 0:
            return "build failed", "see mutation.log"
        st, _, out = run(pc_cmd, log, args.timeout, cwd=scratch)
        if st != 0:
            props = caught_by_proofs_check(out)
            how = "timeout" if st == "timeout" else f"exit {st}"
            return "proofs-check", ", ".join(props) if props else how
        if args.proofs_check_only:
            return "survived", ""
        st, _, out = build_targets(["apsolve_tests", "apsolve_tool"])
        if st != 0:
            return "build failed", "see mutation.log"
        st, _, out = run([tests, "--no-intro", "--minimal"], log, args.timeout, cwd=build)
        if st != 0:
            cases = failed_test_cases(out)
            how = "timeout" if st == "timeout" else f"exit {st}"
            return "test suite", ", ".join(cases[:4]) + (" …" if len(cases) > 4 else "") if cases else how
        return "survived", ""

    t0 = time.time()
    print(f"mutation: baseline build and checks in {scratch}", flush=True)
    verdict, detail = check()
    if verdict != "survived":
        print(f"mutation: the unmutated tree fails ({verdict}: {detail}); see {log}", file=sys.stderr)
        return 3

    rows, survivors = [], 0
    for m in mutants:
        path = os.path.join(tree, m["file"])
        original = open(path, encoding="utf-8").read()
        try:
            with open(path, "w", encoding="utf-8") as f:
                f.write(original.replace(m["find"], m["replace"], 1))
            with open(log, "a", encoding="utf-8") as f:
                f.write(f"\n=== mutant {m['name']}: {m['file']}: {m['find']!r} -> {m['replace']!r}\n")
            start = time.time()
            verdict, detail = check()
        finally:
            with open(path, "w", encoding="utf-8") as f:
                f.write(original)
        seconds = time.time() - start
        if verdict == "survived" and m.get("equivalent"):
            verdict, detail = "equivalent", m["equivalent"]
        elif verdict in ("survived", "build failed"):
            survivors += 1
        rows.append((m, verdict, detail, seconds))
        print(f"{m['name']:28} {verdict:12} {detail}  ({seconds:.0f} s)", flush=True)

    lines = ["| mutant | area | fault | caught by | detail |", "|---|---|---|---|---|"]
    for m, verdict, detail, _ in rows:
        cell = " ".join(detail.split()).replace("|", "\\|")
        lines.append(f"| `{m['name']}` | {m['area']} | {m['fault']} | {verdict} | {cell} |")
    caught = sum(1 for r in rows if r[1] in ("proofs-check", "test suite"))
    summary = (f"{caught} of {len(rows)} mutants caught, {survivors} survived; proofs-check "
               f"--models {args.models} --seed {args.seed}; {time.time() - t0:.0f} s")
    print("\n" + "\n".join(lines) + "\n\n" + summary)
    if args.table:
        with open(args.table, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n\n" + summary + "\n")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
