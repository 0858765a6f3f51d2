"""Shared fixtures: the stage binaries and a small run.

The binaries are built from the tree under test at the start of the session
(`cargo build --release --bins`, a no-op when they are current), so a test
never runs a stale binary left in target/. Set DUSTBALL_BIN to test binaries
built elsewhere instead."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("DUSTBALL_BIN", ROOT / "target" / "release"))


@pytest.fixture(scope="session", autouse=True)
def current_binaries():
    if "DUSTBALL_BIN" not in os.environ:
        subprocess.run(["cargo", "build", "--release", "--bins", "--quiet"], cwd=ROOT, check=True)


def stage(name, *args, check=True):
    exe = BIN / name
    if not exe.exists():
        pytest.fail(f"{exe} is missing (DUSTBALL_BIN={BIN})")
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, check=check, cwd=ROOT)


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("small")
    for name in ["dustball-aggregate", "dustball-entry", "dustball-ablate"]:
        stage(name, "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", run)
    return run
