#!/usr/bin/env bash
# pip install from a clean clone, offline, as docs/python.md tells a user: a git clone of the
# source (committed files only), `pip install --no-index --no-build-isolation .` into a fresh
# `python3 -m venv --system-site-packages`, and `python3 -m build --no-isolation --wheel`
# whose wheel installs into a second fresh venv; each installed copy runs a script from a
# folder outside the clone. Usage: python_pip_install.sh SOURCE_DIR PYTHON
set -euo pipefail
src=$1 python=$2
if ! git -C "$src" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "python_pip_install: $src is not a git work tree; nothing to clone"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git clone -q --no-hardlinks "$src" "$tmp/src"
# ccache (when setup.py finds it) hits across clones with paths relative to the clone.
export CCACHE_BASEDIR="$tmp/src" CCACHE_NOHASHDIR=1
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2}

cat >"$tmp/check.py" <<'EOF'
import importlib.metadata as metadata
import pathlib
import sys

import numpy as np

import apsolve
from apsolve import mdptoolbox

venv, model_file = pathlib.Path(sys.argv[1]).resolve(), sys.argv[2]
here = pathlib.Path(apsolve.__file__).resolve()
assert venv in here.parents, f"apsolve imported from {here}, not from {venv}"
assert metadata.version("apsolve") == apsolve.__version__, (metadata.version("apsolve"),
                                                            apsolve.__version__)
package = here.parent
for name in ("py.typed", "_apsolve.pyi"):
    assert (package / name).is_file(), f"{name} is not installed"
assert list(package.glob("_apsolve*.so")), "the compiled module is not installed"
r = apsolve.solve(apsolve.load(model_file))
assert abs(r.objective - 0.95 ** 6 / 0.05) <= r.error_bound, r.objective
P, R = mdptoolbox.example.forest()
pi = mdptoolbox.mdp.PolicyIteration(P, R, 0.9)
pi.run()
S = R.shape[0]
a = np.array(pi.policy)
exact = np.linalg.solve(np.eye(S) - 0.9 * P[a, np.arange(S)], R[np.arange(S), a])
assert np.max(np.abs(np.array(pi.V) - exact)) <= 1e-12 * np.abs(exact).max(), pi.V
print(f"apsolve {apsolve.__version__} from {package}: Figure 1 objective {r.objective}, "
      f"forest V {pi.V}")
EOF
mkdir "$tmp/elsewhere"
check() {  # VENV: run the script with that venv's interpreter, from outside the clone
  (cd "$tmp/elsewhere" && "$1/bin/python" "$tmp/check.py" "$1" "$src/models/figure1.json")
}

"$python" -m venv --system-site-packages "$tmp/venv"
"$tmp/venv/bin/pip" install -q --no-index --no-build-isolation "$tmp/src"
check "$tmp/venv"

"$tmp/venv/bin/python" -m build --no-isolation --wheel --outdir "$tmp/dist" "$tmp/src" >/dev/null
wheels=("$tmp"/dist/apsolve-*.whl)
[ ${#wheels[@]} -eq 1 ] && [ -f "${wheels[0]}" ] || { echo "no single wheel in $tmp/dist"; exit 1; }
"$python" -m venv --system-site-packages "$tmp/venv2"
"$tmp/venv2/bin/pip" install -q --no-index "${wheels[0]}"
check "$tmp/venv2"
echo "python_pip_install: pip install and the wheel $(basename "${wheels[0]}") work"
