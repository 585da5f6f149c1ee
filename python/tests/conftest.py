"""Shared fixtures: the test data, the CLI of the same build, and a runner for it."""

import json
import os
import subprocess

import pytest

DATA = os.environ.get("ICOCAL_TEST_DATA_DIR", "")
CLI = os.environ.get("ICOCAL_CLI", "")


@pytest.fixture(scope="session")
def data_dir():
    assert os.path.isdir(DATA), "ICOCAL_TEST_DATA_DIR must name tests/data (ctest sets it)"
    return DATA


def run_cli(*args, check=True, statuses=(0,)):
    """Runs the build's `icocal` and returns (status, stdout, stderr); with check, the status
    must be one of statuses."""
    assert os.access(CLI, os.X_OK), "ICOCAL_CLI must name the build's icocal (ctest sets it)"
    r = subprocess.run([CLI, *args], capture_output=True, text=True)
    if check:
        assert r.returncode in statuses, r.stderr
    return r.returncode, r.stdout, r.stderr


def cli_json(*args, statuses=(0,)):
    """The JSON `icocal ARGS --json` prints, as json.loads reads it."""
    return json.loads(run_cli(*args, "--json", statuses=statuses)[1])
