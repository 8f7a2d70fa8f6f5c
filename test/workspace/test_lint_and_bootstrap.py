"""Code style (ruff) and the warm bootstrap path."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from rins_testing import REPO_ROOT, child_env


def test_ruff_check_is_clean():
    ruff = shutil.which("ruff", path=child_env()["PATH"])
    assert ruff, "ruff is not installed in the workspace venv"
    result = subprocess.run(
        [ruff, "check", "--no-cache", "src", "test", "tools", "benchmarks"],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize(
    "command", ["{root}/tools/bootstrap.sh", "tools/bootstrap.sh", "./tools/../tools/bootstrap.sh"]
)
def test_warm_bootstrap_does_nothing(command):
    """./run-tests has just bootstrapped: however it is invoked, nothing is left to do
    (how long that takes is printed by the bootstrap itself, not asserted here)."""
    result = subprocess.run(
        [command.format(root=REPO_ROOT)],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        env=child_env(),
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    assert "install: requirements.lock already installed" in result.stderr, result.stderr
    assert "build: install/ up to date" in result.stderr, result.stderr
    assert "venv: .venv ok" in result.stderr, result.stderr
    assert "kernels: numba cache up to date" in result.stderr, result.stderr
