"""YAML alias bombs ("billion laughs") as parameter values (issue 25).

A value of a few hundred bytes that expands to 9**9 elements through aliases hung every verb
(memory growing at 30 MB/s, SIGINT ignored: the refusal formatted the expanded value). The
loader counts the expanded size on the composed node graph before it constructs anything
(``scenario.MAX_YAML_ELEMENTS``), and a refused value is printed bounded.
"""

from __future__ import annotations

import random
import subprocess
import sys

import pytest

from rins_sim.errors import ConfigError
from rins_sim.world import scenario
from rins_testing import REPO_ROOT, child_env
from rins_testing.faults import alias_bomb

BOMB = alias_bomb(9, 9)  # 387,420,489 scalars in 440 bytes


def _bomb_file(tmp_path, value: str = BOMB):
    path = tmp_path / "bomb.yaml"
    path.write_text(f"/**/imu:\n  ros__parameters:\n    gyro_bias_dph: {value}\n",
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("how", ["sim-file", "sim-set", "run-params", "campaign-params",
                                 "allan-params"])
def test_every_verb_refuses_an_alias_bomb_at_once_on_one_line(tmp_path, how):
    bomb = _bomb_file(tmp_path)
    out = str(tmp_path / "out")
    argv = {
        "sim-file": ["sim", "--params", "config/default.yaml", str(bomb), "--out", out],
        "sim-set": ["sim", "--params", "config/default.yaml", "--set",
                    f"imu.gyro_bias_dph={BOMB}", "--out", out],
        "run-params": ["run", "--params", str(bomb), "--duration", "1", "--log-dir", out],
        "campaign-params": ["campaign", "--params", "config/campaign/mems.yaml", "--params",
                            str(bomb), "--runs", "2", "--workers", "0", "--out", out],
        "allan-params": ["allan", "--params", "config/default.yaml", "--set",
                         f"imu.gyro_bias_dph={BOMB}", "--out", out],
    }[how]
    # a hang (the expanded value walked or printed) fails by the timeout
    proc = subprocess.run([sys.executable, "-m", "rins_nav.cli", *argv], capture_output=True,
                          text=True, env=child_env(), cwd=REPO_ROOT, timeout=300)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ": error: " in ln]
    assert len(errors) == 1 and len(proc.stderr) < 2000, proc.stderr[-2000:]
    assert "gyro_bias_dph" in errors[0] and "YAML aliases" in errors[0], errors[0]


def _expanded(levels: int, width: int) -> int:
    n = 1 + width  # level 0: a list of `width` scalars
    for _ in range(1, levels):
        n = 1 + width * n
    return n


def test_random_alias_structures_load_or_are_refused_quickly_and_boundedly():
    """Seeded: 300 alias structures (1-12 levels, 1-12 wide, in a file or in --set, as an
    array or a scalar parameter's value): refused for size exactly when they expand beyond
    the bound, every refusal at most 1000 characters (and the 300 cases, up to 10**12
    elements written in a few hundred bytes each, load in seconds: a walk of an expanded
    value would not end)."""
    rng = random.Random(25)
    bound = scenario.MAX_YAML_ELEMENTS
    tried = refused_size = refused_other = 0
    default = REPO_ROOT / "config" / "default.yaml"
    for _ in range(300):
        levels, width = rng.randint(1, 12), rng.randint(1, 12)
        n = _expanded(levels, width)
        if abs(n - bound) < 50:  # the document's own few nodes decide there
            continue
        value = alias_bomb(levels, width)
        name = rng.choice(["imu.gyro_bias_dph", "shared.duration_s", "turntable.axis"])
        try:
            if rng.random() < 0.5:
                scenario.load_scenario(default, [f"{name}={value}"])
            else:
                section, key = name.split(".")
                top = "/**" if section == "shared" else f"/**/{section}"
                text = f"{top}:\n  ros__parameters:\n    {key}: {value}\n"
                _load_text(text, default)
            # accepted: only a plain list of three numbers is a valid value of these
            assert (levels, width, name) == (1, 3, "imu.gyro_bias_dph"), (levels, width, name)
        except ConfigError as exc:
            msg = str(exc)
            assert len(msg) <= 1000, msg[:300]
            if "YAML aliases" in msg:
                refused_size += 1
                assert n > bound, (levels, width, n)
            else:
                refused_other += 1
                assert n <= bound, (levels, width, n, msg[:200])
        tried += 1
    print(f"alias structures tried {tried}: refused for size {refused_size}, "
          f"refused as the wrong type {refused_other}, tracebacks 0")
    assert refused_size > 50 and refused_other > 50


def _load_text(text: str, default) -> None:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "fuzz.yaml"
        path.write_text(text, encoding="utf-8")
        scenario.load_scenario([default, path])
