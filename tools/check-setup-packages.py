#!/usr/bin/env python3
"""Checks that tools/setup.sh installs every Debian package the CMake configuration needs.

Two directions, so that a new dependency cannot be forgotten:
  1. every package a module declares (apsolve_debian_packages, collected by configure into
     BUILD/apsolve-debian-packages.txt) is in setup.sh's list;
  2. every file or folder the configuration found (the PATH and FILEPATH entries of
     BUILD/CMakeCache.txt: package configs, libraries, headers, programs) belongs to a Debian
     package that setup.sh installs, directly or as a dependency. This catches a find_package
     whose package was never declared at all.
Exits 0 when both hold, 1 with a list of what is missing, 77 (skipped) without dpkg.

usage: check-setup-packages.py SOURCE_DIR BUILD_DIR
"""
import os
import re
import shutil
import subprocess
import sys

# Cache entries that name no dependency: install destinations, the build's own folders.
IGNORED = re.compile(r"^(CMAKE_INSTALL_|CMAKE_CACHEFILE_DIR|CMAKE_HOME_DIRECTORY|FETCHCONTENT_|"
                     r".*_BINARY_DIR$|.*_SOURCE_DIR$)")


def setup_packages(source):
    text = open(os.path.join(source, "tools", "setup.sh"), encoding="utf-8").read()
    m = re.search(r"^packages=\((.*?)^\)", text, re.S | re.M)
    if not m:
        sys.exit("check-setup-packages: no packages=( ... ) list in tools/setup.sh")
    return set(re.sub(r"#[^\n]*", "", m.group(1)).split())


def closure(packages):
    """The installed packages that `packages` pull in (Depends and Pre-Depends, recursively)."""
    out = subprocess.run(["apt-cache", "depends", "--recurse", "--installed", "--no-recommends",
                          "--no-suggests", "--no-conflicts", "--no-breaks", "--no-replaces",
                          "--no-enhances", *sorted(packages)],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True).stdout
    names = set(packages)
    for line in out.splitlines():
        line = line.strip().lstrip("|")
        if ":" in line:
            line = line.split(":", 1)[1].strip()
        if line and not line.startswith("<"):
            names.add(line.split(":")[0])  # drop an architecture qualifier
    return names


def owners(path):
    p = subprocess.run(["dpkg-query", "-S", path], stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
    if p.returncode != 0:
        return None
    found = set()
    for line in p.stdout.splitlines():
        pkgs = line.rsplit(": ", 1)[0]
        found.update(x.strip().split(":")[0] for x in pkgs.split(","))
    return found


def found_paths(build):
    for line in open(os.path.join(build, "CMakeCache.txt"), encoding="utf-8"):
        m = re.match(r"^([A-Za-z0-9_.+-]+):(PATH|FILEPATH)=(/.*)$", line.rstrip("\n"))
        if m and not IGNORED.match(m.group(1)) and os.path.exists(m.group(3)):
            value = os.path.realpath(m.group(3))
            if not value.startswith(os.path.realpath(build)):
                yield m.group(1), m.group(3)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    source, build = sys.argv[1], sys.argv[2]
    if not shutil.which("dpkg-query") or not shutil.which("apt-cache"):
        print("check-setup-packages: not a Debian system; skipped")
        return 77
    listed = setup_packages(source)
    problems = []
    declared = open(os.path.join(build, "apsolve-debian-packages.txt")).read().split()
    for pkg in declared:
        if pkg not in listed:
            problems.append(f"the configuration declares {pkg}, which tools/setup.sh does not install")
    installed_by_setup = closure(listed)
    checked = 0
    for name, path in found_paths(build):
        pkgs = owners(path) or owners(os.path.realpath(path))
        checked += 1
        if pkgs is None:
            problems.append(f"{name}={path} belongs to no Debian package (installed by hand?)")
        elif not pkgs & installed_by_setup:
            problems.append(f"{name}={path} comes from {', '.join(sorted(pkgs))}, "
                            "which tools/setup.sh does not install")
    print(f"check-setup-packages: {len(declared)} declared packages, {checked} found paths, "
          f"{len(listed)} packages in tools/setup.sh")
    for p in problems:
        print("  " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
