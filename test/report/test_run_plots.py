"""The picture of one run: errors.png of rins sim / replay --offline, solution.png, the rows.

Each PNG is opened (size, not blank, the navigations' colours in it) and one series or more
as the figure holds them is checked against the CSV the run wrote, read back here.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rins_nav import cli
from rins_nav.core.nav_errors import NavErrors
from rins_nav.report import plotter as plotter_mod
from rins_nav.report import run_plots, run_rows
from rins_nav.report.plotter import PlotError, Plotter
from rins_sim.world import earth
from rins_testing import REPO_ROOT

PAPER = REPO_ROOT / "config" / "paper"
BAG = REPO_ROOT / "bags" / "default"
CINS_RGB = (31, 119, 180)  # tab:blue
RINS_RGB = (214, 39, 40)  # tab:red


def read_csv(path: Path) -> np.ndarray:
    """errors.csv read with the standard library (not the module's reader)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    return np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


def open_png(path: Path) -> np.ndarray:
    """The PNG's pixels (h, w, 3); checks it is a real, non-blank image."""
    assert path.is_file() and path.stat().st_size > 20_000, path
    img = np.asarray(Image.open(path).convert("RGB"))
    h, w, _ = img.shape
    assert h >= 500 and w >= 800, img.shape
    inked = np.any(img < 200, axis=-1).mean()
    assert 0.01 < inked < 0.6, inked  # lines and text, not an empty or a black canvas
    return img


def has_colour(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40,
               alpha: float = 1.0) -> bool:
    """Whether the image has a few hundred pixels of a colour (drawn with ``alpha`` on white)."""
    want = alpha * np.array(rgb) + (1.0 - alpha) * 255.0
    d = np.abs(img.astype(int) - want).max(axis=-1)
    return int((d < tol).sum()) > 200


def figure_points(drawn: run_plots.Drawn, label: str, col: int, view: str = "full"
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A series as the figure holds it, back in stamps [s] and SI values."""
    x, y = drawn.lines[(label, view, col)]
    unit, scale, log = drawn.scales[col]
    return x * drawn.t_unit_s + drawn.t_origin_s, y * scale


def assert_rows_of_csv(t: np.ndarray, v: np.ndarray, rows: np.ndarray, col: int,
                       log: bool = False) -> None:
    """Every drawn point is a row of the CSV (its stamp, its value in that column)."""
    i = np.searchsorted(rows[:, 0], t - 1e-9)
    np.testing.assert_allclose(rows[i, 0], t, rtol=0, atol=1e-9)
    want = np.abs(rows[i, 1 + col]) if log else rows[i, 1 + col]
    np.testing.assert_allclose(v, want, rtol=1e-12, atol=1e-300)


# ---------------------------------------------------------------------------------------------
# the rows


def test_keeper_keeps_every_row_up_to_the_budget_and_min_max_per_bin_beyond():
    rng = np.random.default_rng(4)
    n = 10_007
    t = np.arange(n) * 0.1
    v = np.cumsum(rng.standard_normal((n, 3)), axis=0)
    v[500:520, 1] = np.nan
    k = run_rows.RowKeeper(n, 3, points=500)
    at = 0
    for size in rng.integers(1, 700, 100):  # blocks of any size, as rows come
        k.add(t[at:at + size], v[at:at + size])
        at += size
        if at >= n:
            break
    k.add(t[at:], v[at:])
    kept = k.kept()
    step = kept.step
    assert kept.rows == n and kept.decimated and step == 41  # ceil(10007 / 250)
    for c in range(3):
        kt, kv = kept.column(c)
        assert np.all(np.diff(kt) >= 0.0)  # in time order
        idx = np.rint(kt / 0.1).astype(int)
        np.testing.assert_array_equal(kv, v[idx, c])  # each point is a row of the series
        assert kt[-1] == t[-1] and kv[-1] == v[-1, c]  # the last row is drawn
        finite = ~np.isnan(v[:, c])
        assert np.nanmax(kv) == v[finite, c].max() and np.nanmin(kv) == v[finite, c].min()
        for b in range(0, n, step):  # each bin's min and max are among its drawn points
            seg = v[b:b + step, c]
            if np.all(np.isnan(seg)):
                continue
            drawn = kv[(idx >= b) & (idx < b + step)]
            assert np.nanmin(seg) in drawn and np.nanmax(seg) in drawn
    small = run_rows.RowKeeper(300, 3, points=500)
    small.add(t[:300], v[:300])
    s = small.kept()
    assert not s.decimated
    np.testing.assert_array_equal(s.values, v[:300])


def test_read_errors_csv_refuses_another_file(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="header"):
        run_rows.read_errors_csv(p)


# ---------------------------------------------------------------------------------------------
# errors.png from arrays


def _errors(scale: float, n: int = 601) -> NavErrors:
    t = np.arange(n) * 0.1
    ramp = np.stack([t, -t, 0.5 * t], axis=1)
    return NavErrors(t, 1e-5 * scale * ramp, 1e-3 * scale * ramp, 1e-2 * scale * ramp ** 2)


def test_errors_figure_linear_and_log_axes_from_the_data(tmp_path):
    """Peaks within 30 x: linear; 1000 x apart: |error| on a log axis, said on the axis
    and in the note (and in the PNG's Description)."""
    c = run_rows.StackErrors("CINS", run_rows.keep_errors(_errors(1.0)))
    near = run_rows.StackErrors("RINS", run_rows.keep_errors(_errors(0.5)))
    d = run_plots.errors_figure([c, near], tmp_path / "a.png", title="t")
    assert all(not log for _, _, log in d.scales.values())
    assert "y linear" in d.note
    img = open_png(d.path)
    assert has_colour(img, CINS_RGB) and has_colour(img, RINS_RGB)
    far = run_rows.StackErrors("RINS", run_rows.keep_errors(_errors(1e-3)))
    d = run_plots.errors_figure([c, far], tmp_path / "b.png", title="t")
    assert all(log for _, _, log in d.scales.values())
    assert "log |error|" in d.note and "attitude N" in d.note
    assert Image.open(d.path).text["Description"] == d.note
    x, y = d.lines[("RINS", "full", 6)]
    unit, scale, _ = d.scales[6]
    assert unit == "m"  # the panel's largest value, CINS: 1e-2 * 60^2 = 36 m
    np.testing.assert_allclose(y * scale, np.abs(far.full.values[:, 6]), rtol=1e-12)


def test_errors_figure_survives_a_diverged_run(tmp_path):
    e = _errors(1.0)
    e.velocity_mps[300:, 0] = np.inf
    e.position_m[400:, :] = np.nan
    d = run_plots.errors_figure([run_rows.StackErrors("RINS", run_rows.keep_errors(e))],
                                tmp_path / "d.png", title="diverged")
    open_png(d.path)
    _, y = d.lines[("RINS", "full", 3)]
    assert np.all(np.isnan(y[300:]))


def test_decimated_series_keeps_its_peak_and_says_so(tmp_path):
    n = 200_001
    t = np.arange(n) * 1.0
    w = 2 * np.pi / 100.0
    osc = np.stack([np.sin(w * t)] * 3, axis=1) * (1.0 + t[:, None] / n)
    e = NavErrors(t, 1e-4 * osc, 1e-2 * osc, 10.0 * osc)
    k = run_rows.keep_errors(e)
    d = run_plots.errors_figure([run_rows.StackErrors("RINS", k)], tmp_path / "l.png",
                                title="long")
    assert d.t_unit_s == 3600.0  # 55 h: in hours
    assert f"min and max of every {k.step}" in d.note and "200001 rows" in d.note
    x, y = figure_points(d, "RINS", 8)
    assert y.shape[0] <= run_rows.MAX_POINTS + 1
    assert y.max() == pytest.approx(e.position_m[:, 2].max(), rel=1e-12)
    assert y.min() == pytest.approx(e.position_m[:, 2].min(), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# solution.png


def _track(n: int = 3000):
    t = np.arange(n) * 0.5
    lat0, lon0 = np.deg2rad(35.7), np.deg2rad(51.4)
    r = 2000.0  # a 2 km circle, heading along it
    ang = 2 * np.pi * t / t[-1]
    north, east = r * np.sin(ang), r * (1 - np.cos(ang))
    rm, rn = (float(x) for x in earth.radii(lat0))
    lat = lat0 + north / rm
    lon = lon0 + east / (rn * np.cos(lat0))
    v = np.stack([np.gradient(north, t), np.gradient(east, t), np.zeros(n)], axis=1)
    yaw = np.arctan2(v[:, 1], v[:, 0])
    rpy = np.stack([0.01 * np.sin(t), 0.02 * np.cos(t), yaw], axis=1)
    return t, lat, lon, np.full(n, 12.0), v, rpy, north, east


def test_solution_figure_track_and_filter_sigma(tmp_path):
    t, lat, lon, h, v, rpy, north, east = _track()
    sigma = np.tile(np.array([1e-3, 1e-3, 5e-3, 0.01, 0.01, 0.02, 1.0, 1.0, 2.0]),
                    (t.shape[0], 1)) * (1 + t[:, None] / 100)
    sol = run_rows.Solution(t, lat, lon, h, v, rpy, sigma)
    d = run_plots.solution_figure(sol, tmp_path / "s.png", title="a foreign bag")
    open_png(d.path)
    x, y = d.lines[("track", "en", 0)]
    unit, scale, _ = d.scales[-1]
    assert unit == "km"
    # the local east-north from the module equals the circle the positions came from (every
    # ceil(n / MAX_POINTS)-th position drawn, and the last)
    sel = np.union1d(np.arange(0, 3000, -(-3000 // run_rows.MAX_POINTS)), [2999])
    np.testing.assert_allclose(x * scale, east[sel], atol=1.0)
    np.testing.assert_allclose(y * scale, north[sel], atol=1.0)
    assert ("sigma", "position", 0) in d.lines and "log" in d.note


def test_solution_figure_with_errors_against_a_reference(tmp_path):
    t, lat, lon, h, v, rpy, *_ = _track(800)
    e = _errors(1.0, 800)
    sig = run_rows.RowKeeper(800, 9)
    sig.add(t, np.full((800, 9), 0.5))
    ref = run_rows.StackErrors("reference", run_rows.keep_errors(e), sigma=sig.kept())
    d = run_plots.solution_figure(run_rows.Solution(t, lat, lon, h, v, rpy),
                                  tmp_path / "r.png", title="against the reference",
                                  errors=ref)
    open_png(d.path)
    x, y = d.lines[("reference", "full", 4)]
    unit, scale, _ = d.scales[4]
    np.testing.assert_allclose(y * scale, e.velocity_mps[:, 1], rtol=1e-12)
    assert ("reference", "sigma", 4) in d.lines


# ---------------------------------------------------------------------------------------------
# the verbs


@pytest.fixture
def captured(monkeypatch):
    """What the verbs' plotters returned (the figure's series, drawn by the helper)."""
    got: list[tuple[run_plots.Drawn, bool]] = []
    orig = Plotter.errors

    def errors(self, *a, **kw):
        d = orig(self, *a, **kw)
        got.append((d, self.forked))
        return d

    monkeypatch.setattr(Plotter, "errors", errors)
    return got


def test_rins_sim_compare_cins_draws_both_against_their_csv(tmp_path, capsys, captured):
    """rins sim --compare-cins: the RINS and its CINS counterpart through the navigator,
    both on errors.png, each series the rows of its errors.csv, with the closed form."""
    out = tmp_path / "run"
    assert cli.main(["sim", "--params", str(PAPER / "gyro_bias_rins.yaml"), "--duration",
                     "30", "--compare-cins", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert f"wrote {out / 'errors.png'} in " in text and "% of the" in text
    img = open_png(out / "errors.png")  # full mechanization translucent under the closed form
    assert has_colour(img, CINS_RGB, alpha=0.55) and has_colour(img, RINS_RGB, alpha=0.55)
    (d, forked), = captured
    assert forked and d.figure is None  # drawn by the helper process
    rins, cins = read_csv(out / "errors.csv"), read_csv(out / "cins" / "errors.csv")
    assert rins.shape == cins.shape == (301, 10)
    for label, rows in (("RINS", rins), ("CINS", cins)):
        for col in range(9):
            t, v = figure_points(d, label, col)
            assert_rows_of_csv(t, v, rows, col, log=d.scales[col][2])
    # CINS: the gyro bias integrates in every axis; RINS turning about x keeps pitch small
    assert abs(cins[-1, 2]) > 50 * abs(rins[-1, 2])
    assert ("RINS", "overlay", 1) in d.lines  # the closed form of the paper case


def test_rins_sim_no_plot_and_compare_cins_refused_for_a_cins(tmp_path, capsys, captured):
    out = tmp_path / "np"
    assert cli.main(["sim", "--params", str(PAPER / "gyro_bias_cins.yaml"), "--duration",
                     "5", "--out", str(out), "--no-progress", "--no-plot"]) == 0
    assert not (out / "errors.png").exists() and not captured
    assert "errors.png" not in capsys.readouterr().out
    assert cli.main(["sim", "--params", str(PAPER / "gyro_bias_cins.yaml"), "--duration",
                     "5", "--out", str(out), "--compare-cins"]) == 2
    err = capsys.readouterr().err
    assert "--compare-cins" in err and "nav.mode: cins" in err and "Traceback" not in err


def test_replay_offline_draws_both_stacks_of_the_bag(tmp_path, capsys, captured):
    out = tmp_path / "re"
    assert cli.main(["replay", str(BAG), "--offline", "--out", str(out)]) == 0
    assert f"wrote {out / 'errors.png'}" in capsys.readouterr().err
    open_png(out / "errors.png")
    (d, _), = captured
    for label in ("CINS", "RINS"):
        rows = read_csv(out / label.lower() / "errors.csv")
        for col in (0, 4, 8):
            t, v = figure_points(d, label, col)
            assert_rows_of_csv(t, v, rows, col, log=d.scales[col][2])


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


def test_plotter_helpers_end_with_it_and_report_errors(tmp_path):
    """The helper (and the second one it forks) are gone after close, whether it drew or
    not; a figure it cannot write is a PlotError naming the reason, not a hang."""
    # children of this process from earlier tests (a suite worker runs many files) are not
    # the plotter's
    before = set(_children(os.getpid()))
    p = Plotter()
    assert p.forked
    helper = p._proc.pid
    d = p.errors([run_rows.StackErrors("RINS", run_rows.keep_errors(_errors(1.0)))],
                 tmp_path / "ok.png", title="t")
    open_png(d.path)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(PlotError, match="Error"):
        p.errors([run_rows.StackErrors("RINS", run_rows.keep_errors(_errors(1.0)))],
                 blocker / "sub" / "x.png", title="t")
    p.close()
    assert not _children(helper) and not Path(f"/proc/{helper}").exists()
    early = Plotter()  # closed while it still imports matplotlib: killed, not waited for
    pid = early._proc.pid
    early.close()
    assert not Path(f"/proc/{pid}").exists() and set(_children(os.getpid())) <= before


def test_inline_plotter_draws_in_this_process(tmp_path):
    with Plotter(fork=False) as p:
        assert not p.forked
        d = p.errors([run_rows.StackErrors("CINS", run_rows.keep_errors(_errors(1.0)))],
                     tmp_path / "i.png", title="inline")
    assert d.figure is not None
    open_png(d.path)
    assert plotter_mod.PART_B  # the split the forked helpers use


def test_replay_of_a_foreign_bag_draws_solution_png_with_the_reference_errors(
        tmp_path, capsys, captured, monkeypatch):
    """A bag rins did not write (a driver's IMU in FLU and a 20 Hz Odometry reference),
    navigated with the hardware parameters: solution.png, its track the solution.csv
    positions on the local east-north map, its error panels the errors.csv rows."""
    import math

    from rins_sim.world.scenario import load_scenario
    from rins_testing import foreign_bag as fb
    from rins_testing.hil_peer import streams

    got = []
    orig = Plotter.solution
    monkeypatch.setattr(Plotter, "solution",
                        lambda self, *a, **kw: got.append(orig(self, *a, **kw)) or got[-1])
    hw = fb.hardware_params(tmp_path)
    s = streams(load_scenario(hw))
    store = fb.typestore()
    t_ref = s.imu_ns[::5]
    tr = s.world.truth((t_ref - s.imu_ns[0]) * 1e-9 + (s.imu_ns[0] * 1e-9 - fb.EPOCH))
    odom = fb.odometry_messages(store, t_ref, tr.C_nb, tr.v_n, tr.lat_rad, tr.lon_rad, tr.h_m,
                                (math.radians(fb.LAT), math.radians(fb.LON), 0.0))
    imu = fb.Topic("/imu/data", "sensor_msgs/msg/Imu",
                   fb.imu_messages(fb.typestore_with_rins_msgs(), s.imu_ns, s.omega_is_s,
                                   s.f_s, axes="flu", frame_id="imu_link"))
    fb.write_bag(tmp_path / "ref", [imu, fb.Topic("/ins/odom", "nav_msgs/msg/Odometry", odom)])
    out = tmp_path / "o"
    assert cli.main(["replay", str(tmp_path / "ref"), "--offline", "--params", str(hw),
                     "--set", "nav.imu_axes=flu", "--reference", "/ins/odom", "--out",
                     str(out)]) == 0
    assert f"wrote {out / 'solution.png'}" in capsys.readouterr().err
    assert not captured and not (out / "errors.png").exists()
    open_png(out / "solution.png")
    (d,) = got
    sol = read_csv(out / "solution.csv")  # t_s, lat_deg, lon_deg, h_m, ...
    x, y = d.lines[("track", "en", 0)]
    unit, scale, _ = d.scales[-1]
    lat, lon = np.radians(sol[:, 1]), np.radians(sol[:, 2])
    rm, rn = (float(v) for v in earth.radii(lat[0]))
    north, east = (lat - lat[0]) * rm, (lon - lon[0]) * rn * np.cos(lat[0])
    sel = np.union1d(np.arange(0, len(sol), -(-len(sol) // run_rows.MAX_POINTS)),
                     [len(sol) - 1])
    tol = 0.05 + 1e-4 * float(np.max(np.hypot(east, north)))  # flat earth over the track
    np.testing.assert_allclose(x * scale, east[sel], atol=tol)
    np.testing.assert_allclose(y * scale, north[sel], atol=tol)
    rows = read_csv(out / "errors.csv")
    for col in (0, 4, 7):
        t, v = figure_points(d, "reference", col)
        assert_rows_of_csv(t, v, rows, col)


def test_rins_sim_with_the_filter_draws_its_sigma_band_and_no_free_inertial_view(
        tmp_path, captured):
    """nav.filter ekf with fixes: the 1-sigma band of each panel is filter.csv's sigma of
    that channel; the closed form (free-inertial) is not overlaid on the corrected run."""
    out = tmp_path / "ekf"
    assert cli.main(["sim", "--params", str(PAPER / "gyro_bias_rins.yaml"), "--duration",
                     "20", "--set", "nav.filter=ekf", "--set", "nav.fix_rate_hz=1.0",
                     "--out", str(out), "--no-progress"]) == 0
    open_png(out / "errors.png")
    (d, _), = captured
    lines = (out / "filter.csv").read_text().splitlines()
    names = lines[0].split(",")
    f = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    sig = [names.index(f"sigma_{q}_{a}_{u}") for q, u in (("psi", "rad"), ("dv", "mps"),
                                                           ("dr", "m")) for a in "ned"]
    for col in range(9):
        assert ("RINS", "overlay", col) not in d.lines
        x, y = d.lines[("RINS", "sigma", col)]  # the band's outline: -sigma then +sigma
        unit, scale, log = d.scales[col]
        t = x * d.t_unit_s + d.t_origin_s
        upper = y > 0.0
        i = np.searchsorted(f[:, 0], t[upper] - 1e-9)
        np.testing.assert_allclose(y[upper] * scale, f[i, sig[col]], rtol=1e-9)
