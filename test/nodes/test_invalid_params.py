"""Each installed node executable refuses an invalid parameter: one line naming it, exit 2.

The executables are started all at once (a Python start-up each), as ``ros2 run`` would
start them, with the default scenario file and one bad value on the command line.
"""

from __future__ import annotations

import subprocess

from rins_sim.errors import ConfigError
from rins_sim.world import scenario as sc
from rins_testing import INSTALL, REPO_ROOT, child_env

DEFAULT = REPO_ROOT / "config" / "default.yaml"

#: (package, executable, -p item, parameter key, value as validated)
CASES = [
    ("rins_sim", "turntable_node", "encoder_rate_hz:=0.0", "turntable.encoder_rate_hz", 0.0),
    ("rins_sim", "imu_node", "gyro_arw_dpsh:=-1.0", "imu.gyro_arw_dpsh", -1.0),
    ("rins_sim", "imu_node", "seed:=1.5", "imu.seed", 1.5),
    ("rins_nav", "nav_node", "earth_model:=flat", "nav.earth_model", "flat"),
    ("rins_nav", "nav_node", "max_wait_s:=2", "nav.max_wait_s", 2),
    ("rins_sim", "clock_node", "real_time_factor:=0.0", "clock.real_time_factor", 0.0),
]


def _expected(key: str, value: object) -> str:
    section, _, name = key.partition(".")
    if section == "clock":
        from rins_sim.nodes.clock_node import PARAMS

        spec = next(p for p in PARAMS if p.name == name)
    else:
        spec = sc.param(section, name)
    try:
        sc.validate_value(spec, value)
    except ConfigError as exc:
        return str(exc)
    raise AssertionError(f"{key}={value!r} is valid")


def test_each_node_refuses_an_invalid_parameter_with_exit_status_2():
    procs = []
    for package, exe, item, key, value in CASES:
        path = INSTALL / package / "lib" / package / exe
        # -p values lose against the file's /**/<node> keys, so the file is not given for
        # parameters it sets per node; the defaults are valid
        args = [str(path), "--ros-args", "-p", item]
        procs.append((key, value, subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=child_env(), cwd=REPO_ROOT)))
    for key, value, proc in procs:
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 2, f"{key}: exit {proc.returncode}\n{out}"
        errors = [ln for ln in out.splitlines() if "[ERROR]" in ln]
        assert len(errors) == 1, out
        assert errors[0].endswith(_expected(key, value)), out
        assert "Traceback" not in out


def test_unknown_parameter_and_impossible_scenario_are_refused():
    exe = INSTALL / "rins_nav" / "lib" / "rins_nav" / "nav_node"
    runs = {
        "unknown": [str(exe), "--ros-args", "-p", "rate_dps:=10.0"],
        "file": [str(exe), "--ros-args", "--params-file", str(DEFAULT), "-p",
                 "epoch_s:=2147483600.0"],
        "alone": [str(exe), "--ros-args", "-p", "config_timeout_s:=0.5"],
    }
    procs = {k: subprocess.Popen(v, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                 env=child_env(), cwd=REPO_ROOT) for k, v in runs.items()}
    out = {k: p.communicate(timeout=60)[0] for k, p in procs.items()}
    assert procs["unknown"].returncode == 2
    assert "unknown parameter nav.rate_dps; it belongs to 'turntable'" in out["unknown"]
    assert procs["file"].returncode == 2
    assert "shared.epoch_s + shared.duration_s = 2147484200.0 s is past" in out["file"]
    # no imu node to read the IMU rate from: said so, after the bounded wait
    assert procs["alone"].returncode == 2
    assert "no parameter service of /imu within 0.5 s" in out["alone"]


def test_a_params_file_rcl_cannot_read_is_one_line_exit_2(tmp_path):
    """Missing, unparsable, not a mapping, an alias bomb, a dangling --params-file: each is
    one [ERROR] line naming the file (and line), exit 2, no rcl traceback (issue 25)."""
    from rins_testing.faults import alias_bomb

    files = {
        "missing": (tmp_path / "absent.yaml", "cannot read it: No such file or directory"),
        "syntax": (tmp_path / "syntax.yaml", "syntax.yaml:3:1: not valid YAML"),
        "list": (tmp_path / "list.yaml", "expected a mapping of node names"),
        "bomb": (tmp_path / "bomb.yaml", "imu.gyro_bias_dph: the value expands"),
        "binary": (tmp_path / "binary.yaml", "not UTF-8 text"),
    }
    files["syntax"][0].write_text("/**:\n  ros__parameters: {duration_s: [1.0\n")
    files["list"][0].write_text("- 1.0\n- 2.0\n")
    files["bomb"][0].write_text(f"/**/imu:\n  ros__parameters:\n    gyro_bias_dph: "
                                f"{alias_bomb(9, 9)}\n")
    files["binary"][0].write_bytes(b"/**:\n  ros__parameters:\n    x: \xff\xfe\n")
    exe = str(INSTALL / "rins_nav" / "lib" / "rins_nav" / "nav_node")
    procs = [(want, subprocess.Popen([exe, "--ros-args", "--params-file", str(path)],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, env=child_env(), cwd=REPO_ROOT))
             for path, want in files.values()]
    procs.append(("--params-file: expected a file after it",
                  subprocess.Popen([exe, "--ros-args", "--params-file"], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, env=child_env(),
                                   cwd=REPO_ROOT)))
    for want, proc in procs:
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 2, (want, proc.returncode, out)
        assert "Traceback" not in out and "RCLError" not in out, out
        errors = [ln for ln in out.splitlines() if "[ERROR]" in ln]
        assert len(errors) == 1 and want in errors[0], (want, out)
