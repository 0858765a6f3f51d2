"""Shared fixtures: the stage binaries (built by `make test` / .ci/run) and a small run."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("DUSTBALL_BIN", ROOT / "target" / "release"))


def stage(name, *args, check=True):
    exe = BIN / name
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run `cargo build --release` first (make test does)")
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, check=check, cwd=ROOT)


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("small")
    for name in ["dustball-aggregate", "dustball-entry", "dustball-ablate"]:
        stage(name, "--config", ROOT / "pipeline.toml", "--scene", "small", "--run-dir", run)
    return run
