"""Every verb's path options are checked before any work: one line, exit status 2.

In process through :func:`rins_nav.cli.main`; the work each verb would do (a simulation,
the report's runs, the pipeline's nodes, a recorder, a re-navigation) is replaced by a
function that fails the test, so a refusal is shown to come before it.
"""

from __future__ import annotations

import textwrap

import pytest

from rins_nav import cli
from rins_testing import REPO_ROOT

DEFAULT = REPO_ROOT / "config" / "default.yaml"
BAG = REPO_ROOT / "bags" / "default"


def _no_work(*_args, **_kwargs):
    raise AssertionError("the verb started its work before refusing a path")


@pytest.fixture
def no_work(monkeypatch):
    import rins_nav.bag.renav as renav
    import rins_nav.core.offline as offline
    import rins_nav.live.pipeline as pipeline
    import rins_nav.verbs.record as record
    import rins_nav.verbs.report as report

    monkeypatch.setattr(offline, "run_offline", _no_work)  # rins sim imports it when it runs
    monkeypatch.setattr(report, "make_report", _no_work)
    monkeypatch.setattr(pipeline.Pipeline, "run", _no_work)
    monkeypatch.setattr(record, "record", _no_work)
    monkeypatch.setattr(renav, "renavigate_bag", _no_work)


def _one_line(capsys, verb: str) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rins {verb}: error: "), err
    return lines[0]


@pytest.fixture
def blocker(tmp_path):
    """A regular file: nothing can be created below it."""
    f = tmp_path / "file"
    f.write_text("x")
    return f


def test_sim_checks_out_before_simulating(tmp_path, capsys, no_work, blocker):
    base = ["sim", "--params", str(DEFAULT), "--duration", "0.05"]
    assert cli.main([*base, "--out", str(blocker / "out")]) == 2
    line = _one_line(capsys, "sim")
    assert f"--out {blocker / 'out'}: cannot write there" in line
    assert cli.main([*base, "--out", str(blocker)]) == 2
    assert "exists and is not a directory" in _one_line(capsys, "sim")
    assert cli.main([*base, "--out", ""]) == 2
    assert "argument --out: an empty path is not allowed" in capsys.readouterr().err
    assert cli.main([*base[:2], "", *base[3:], "--out", str(tmp_path / "o")]) == 2
    assert "argument --params: an empty path" in capsys.readouterr().err


def test_run_checks_record_and_log_dir_before_any_node(tmp_path, capsys, no_work, blocker):
    base = ["run", "--params", str(DEFAULT), "--duration", "1"]
    existing = tmp_path / "bag"
    existing.mkdir()
    assert cli.main([*base, "--record", str(existing)]) == 2
    assert _one_line(capsys, "run") == (f"rins run: error: {existing}: exists already; a bag "
                                        "is never overwritten (choose a new --record "
                                        "directory)")
    assert cli.main([*base, "--record", str(blocker / "bag")]) == 2
    assert "cannot create it" in _one_line(capsys, "run")
    assert cli.main([*base, "--log-dir", str(blocker / "logs")]) == 2
    assert "--log-dir " in _one_line(capsys, "run")
    assert cli.main([*base, "--set", "imu.rate_hz=-5.0"]) == 2
    assert "--set imu.rate_hz=-5.0: imu.rate_hz" in _one_line(capsys, "run")


def test_record_replay_report_and_bag_info_check_their_paths(tmp_path, capsys, no_work,
                                                             blocker):
    existing = tmp_path / "bag"
    existing.mkdir()
    assert cli.main(["record", "--out", str(existing)]) == 2
    assert "exists already" in _one_line(capsys, "record")
    assert cli.main(["record", "--out", str(tmp_path / "b2"), "--ready-file",
                     str(blocker / "ready")]) == 2
    assert "--ready-file " in _one_line(capsys, "record")
    assert cli.main(["replay", str(BAG), "--offline", "--out", str(blocker / "o")]) == 2
    assert "--out " in _one_line(capsys, "replay")
    assert cli.main(["replay", str(BAG), "--offline", "--out", str(tmp_path / "o"),
                     "--params", str(tmp_path / "nope.yaml")]) == 2
    assert "--params " in _one_line(capsys, "replay")
    assert cli.main(["report", "--out", str(blocker / "r")]) == 2
    assert "--out " in _one_line(capsys, "report")
    assert cli.main(["report", "--latitude", "95", "--out", str(tmp_path / "r")]) == 2
    assert _one_line(capsys, "report") == (
        "rins report: error: --latitude 95: shared.latitude_deg: 95.0 is out of range; "
        "allowed [-89.9, 89.9] deg")
    assert cli.main(["bag", "info", ""]) == 2
    assert "argument BAG: an empty path" in capsys.readouterr().err


def test_sim_warns_once_about_an_ideal_imu(tmp_path, capsys):
    p = tmp_path / "ideal.yaml"
    p.write_text("/**:\n  ros__parameters:\n    duration_s: 0.05\n")
    assert cli.main(["sim", "--params", str(p), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert err.count("rins sim: warning: every IMU error is zero") == 1
    assert cli.main(["sim", "--params", str(DEFAULT), "--duration", "0.05", "--out",
                     str(tmp_path / "o2")]) == 0
    assert "warning" not in capsys.readouterr().err


def test_report_refuses_runs_that_do_not_fit_in_memory():
    from rins_nav.report import cases
    from rins_nav.report import make as report
    from rins_sim.errors import ConfigError
    from rins_sim.world.scenario import load_scenario

    long = load_scenario(None, [("shared.duration_s=1000000.0", "config/paper/x.yaml:3")])
    plan = cases.Plan(quick=False, duration_s=1e6, latitude_deg=35.7,
                      jobs=tuple(cases.Job("paper", f"k{i}", "k", long) for i in range(50)))
    need = report.check_memory(plan, available=10**15)
    assert need == pytest.approx(8 * (28 * 50 * 1e7 + 80 * 1e7), rel=1e-6)
    with pytest.raises(ConfigError, match=r"50 runs of 1e\+06 s would hold 5e\+08 error rows, "
                                          r"about 118 GB, more than 80% of the 8 GB "
                                          r"available \(from shared\.duration_s = 1e\+06 s "
                                          r"\(config/paper/x\.yaml:3\)"):
        report.check_memory(plan, available=8 * 10**9)


def test_a_closed_stdout_pipe_ends_quietly(tmp_path, monkeypatch, capsys):
    (tmp_path / "rins_fake_pipe.py").write_text(textwrap.dedent("""
        def add_arguments(parser):
            pass

        def run(args):
            raise BrokenPipeError(32, "Broken pipe")
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(cli, "_silence_stdout", lambda: None)  # keep pytest's stdout
    status = cli.main(["pipe"], verb_table={"pipe": ("rins_fake_pipe", "closes the pipe")})
    assert status == cli.EXIT_BROKEN_PIPE == 141
    assert capsys.readouterr().err == ""
