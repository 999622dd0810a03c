"""Shared fixtures: where the build tree and the shipped models are, and the CLI."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

SOURCE = pathlib.Path(os.environ.get("APSOLVE_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("APSOLVE_BUILD_DIR", SOURCE / "build"))
sys.path.insert(0, str(BUILD / "python"))
sys.path.insert(0, str(pathlib.Path(__file__).parent))

CLI = BUILD / "bin" / "apsolve"
SHIPPED_MODELS = sorted((SOURCE / "models").glob("*.json"))


def run_cli(model_path, out_path, *args):
    """apsolve MODEL -o OUT ARGS; returns the ap-solution/1 document."""
    proc = subprocess.run([str(CLI), str(model_path), "-q", "-o", str(out_path), *args],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return json.loads(pathlib.Path(out_path).read_text())


@pytest.fixture
def cli():
    if not CLI.exists():
        pytest.fail(f"{CLI} is not built")
    return run_cli
