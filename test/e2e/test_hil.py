"""The navigation node on hardware topics: alone, parameters only, measured stamps.

A foreign driver process (:mod:`rins_testing.hil_peer`, plain rclpy, not rins_sim) publishes
instantaneous rate samples and encoder readings with +-5 % stamp jitter and 1 % of them
dropped, and no truth. The installed ``nav_node`` runs by itself (no imu or turntable node
to ask; ``nav.config_source: parameters``, ``nav.time_base: stamps``,
``nav.initial_state: parameters``). It must navigate, publish ``nav/state`` (and no
``nav/error``), report what was missing, give exactly what the streaming core gives on the
same messages in process, and stay within the stated bound of the grid solution.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from rins_msgs.msg import NavError, NavState
from rins_nav.core.nav_errors import nav_errors
from rins_nav.core.offline import run_offline
from rins_nav.core.stream import StreamConfig, StreamNavigator
from rins_sim.ros import convert as rc
from rins_sim.ros.node import DIAGNOSTICS_TOPIC, diagnostic_values, output_qos
from rins_sim.world.scenario import load_scenario
from rins_testing import INSTALL, REPO_ROOT, child_env, spin_until
from rins_testing.hil_peer import BODY, FRAME, streams

NAV_NODE = str(INSTALL / "rins_nav" / "lib" / "rins_nav" / "nav_node")
DURATION = 20.0

SCENARIO = f"""\
/**:
  ros__parameters:
    duration_s: {DURATION}
    epoch_s: 1000.0
    latitude_deg: 35.7
    longitude_deg: 51.4
    sensor_frame_id: {FRAME}
    body_frame_id: {BODY}
/**/turntable:
  ros__parameters:
    scheme: continuous
    axis: x
    rate_dps: 36.0
    encoder_rate_hz: 100.0
/**/imu:
  ros__parameters:
    rate_hz: 200.0
    output: rate
    gyro_bias_dph: [10.0, -20.0, 30.0]
    accel_bias_mps2: [0.01, -0.02, 0.03]
    gyro_scale_factor_ppm: [300.0, 200.0, -100.0]
/**/nav:
  ros__parameters:
    mode: rins
    output_rate_hz: 10.0
    time_base: stamps
    config_source: parameters
    imu_rate_hz: 200.0
    imu_output: rate
    table_axes: x
    encoder_rate_hz: 100.0
    initial_state: parameters
    initial_latitude_deg: 35.7
    initial_longitude_deg: 51.4
    initial_height_m: 0.0
    initial_rpy_deg: [0.0, 0.0, 0.0]
    initial_velocity_ned_mps: [0.0, 0.0, 0.0]
"""

#: Stated bound: the stamps solution's position error stays within this of the grid one's
#: (both against the truth), relative to the grid error, at every row (plus 5 cm).
POSITION_BOUND = 0.02
#: ... and its attitude error within this [rad] of the grid one's.
ATTITUDE_BOUND = 2e-6


def _grid_reference(path):
    """The same world on the sample grid (rins sim; rate output, true initial state)."""
    sc = load_scenario(path, ["nav.time_base=grid", "nav.config_source=peers",
                              "nav.initial_state=world"])
    return run_offline(sc, open_loop=False)


def _errors_of(states, world, epoch_ns):
    t_rel = (np.array([s[0] for s in states]) - epoch_ns) * 1e-9
    tr = world.truth(t_rel)
    return nav_errors(t_rel, tr.C_nb, tr.v_n, tr.lat_rad, tr.lon_rad, tr.h_m,
                      np.array([s[1] for s in states]), np.array([s[2] for s in states]),
                      np.array([s[3] for s in states]), np.array([s[4] for s in states]),
                      np.array([s[5] for s in states]))


def test_nav_node_alone_on_a_foreign_driver(ros_node, spawn, tmp_path):
    path = tmp_path / "hil.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    sc = load_scenario(path)
    states: dict[int, NavState] = {}
    errors: list[NavError] = []
    diag: dict[str, dict[str, str]] = {}

    def on_state(msg: NavState) -> None:
        states[rc.from_time(msg.header.stamp)] = msg

    from diagnostic_msgs.msg import DiagnosticArray

    ros_node.create_subscription(NavState, "/hil/nav/state", on_state, output_qos())
    ros_node.create_subscription(NavError, "/hil/nav/error", errors.append, output_qos())
    ros_node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: diag.update({s.name: diagnostic_values(s) for s in arr.status}), 100)
    env = child_env()
    nav = spawn([NAV_NODE, "--ros-args", "-r", "__ns:=/hil", "--params-file",
                            str(path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True, env=env, cwd=REPO_ROOT)
    peer = spawn([sys.executable, "-m", "rins_testing.hil_peer", "--params",
                             str(path), "--ns", "/hil"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO_ROOT)
    try:
        hil = streams(sc)
        t_last = hil.t_imu_rel_s[-1]
        n_rows = int(np.floor(t_last * 10.0 + 1e-9)) + 1  # rows at t0 + j / 10 Hz
        spin_until(ros_node, lambda: len(states) >= n_rows - 1 and peer.poll() is not None,
                   240.0, what=lambda: f"{len(states)} of {n_rows} states, peer "
                   f"{peer.poll()}")
        out = peer.stdout.read()
        assert peer.returncode == 0, out
        spin_until(ros_node, lambda: int(diag.get("/hil/nav", {}).get("integrated_imu", -1))
                   >= hil.imu_ns.shape[0] - 3, 30.0, what=lambda: str(diag.get("/hil/nav")))
    finally:
        nav.terminate()
        nav_out = nav.communicate(timeout=30)[0]
    assert nav.returncode == 0, nav_out
    assert errors == []  # no truth, no errors
    d = diag["/hil/nav"]
    assert d["time_base"] == "stamps"
    assert all(int(v) == 0 for k, v in d.items() if k.startswith("rejected_")), d
    # what was dropped is reported: the driver dropped about 1 % of each stream
    n_imu_nominal = sc.n_imu_samples
    missing = int(d["missing_imu"])
    assert abs(missing - (n_imu_nominal + 1 - hil.imu_ns.shape[0])) <= 3, d
    assert int(d["missing_encoder"]) > 0

    # the node gives what the core gives on the same messages, bit for bit
    core = StreamNavigator(StreamConfig.from_scenario(sc))
    ie = 0
    for i in range(hil.imu_ns.shape[0]):
        while ie < hil.enc_ns.shape[0] and hil.enc_ns[ie] <= hil.imu_ns[i]:
            core.push_encoder(int(hil.enc_ns[ie]), hil.angles_rad[ie], hil.rates_rps[ie])
            ie += 1
        core.push_imu(int(hil.imu_ns[i]), hil.omega_is_s[i], hil.f_s[i])
        core.poll()
    for j in range(ie, hil.enc_ns.shape[0]):
        core.push_encoder(int(hil.enc_ns[j]), hil.angles_rad[j], hil.rates_rps[j])
    core.poll()
    rows = [b for b in core.take()]
    want = {}
    for b in rows:
        for values in rc.nav_state_values(b.stamp_ns.tolist(), NavState.MODE_RINS, b.C_nb,
                                          b.v_n, b.lat_rad, b.lon_rad, b.h_m,
                                          b.samples.tolist()):
            want[values[0] * 1_000_000_000 + values[1]] = values
    assert len(states) >= n_rows - 1 and set(states) <= set(want)
    for stamp, msg in states.items():
        o, v = msg.orientation, msg.velocity_ned
        got_values = [o.x, o.y, o.z, o.w, v.x, v.y, v.z, msg.latitude, msg.longitude,
                      msg.height, msg.imu_samples]
        w = want[stamp]
        assert got_values == [*w[3:7], *w[10:13], w[13], w[14], w[15], w[16]], stamp

    # within the stated bound of the grid solution (both against the truth)
    epoch_ns = 1000 * 1_000_000_000
    got = _errors_of([rc.nav_state_from_msg(states[s]) for s in sorted(states)], hil.world,
                     epoch_ns)
    ref = _grid_reference(path)
    t_ref = ref.t_s - 1000.0
    for i, t in enumerate(got.t_s.tolist()):
        j = int(np.argmin(np.abs(t_ref - t)))
        if abs(t_ref[j] - t) > 0.006:
            continue
        dp = np.linalg.norm(got.position_m[i] - ref.errors.position_m[j])
        scale = np.linalg.norm(ref.errors.position_m[j])
        assert dp <= POSITION_BOUND * scale + 0.05, (t, dp, scale)
        da = np.max(np.abs(got.attitude_rad[i] - ref.errors.attitude_rad[j]))
        assert da <= ATTITUDE_BOUND, (t, da)


FILTER_SETTINGS = """\
    filter: ekf
    fix_rate_hz: 1.0
    fix_sigma_m: 1.0
    fix_source: topic
    filter_noise: parameters
    filter_gyro_bias_sigma_dph: 40.0
    filter_accel_bias_sigma_mps2: 0.04
    filter_position_sigma_m: 1.0
"""


def test_nav_node_filter_on_a_foreign_drivers_gnss_fixes(ros_node, spawn, tmp_path):
    """The filter on hardware topics: the driver also publishes ``sensor_msgs/NavSatFix`` on
    ``gnss/fix`` at 1 Hz (1 m noise); the node accounts for every fix on its /diagnostics
    (used, or dropped when it arrived after the solution the filter remembers: this driver
    publishes far faster than real time, and under load DDS delivers some fixes seconds of
    stamps after the IMU samples of their epoch), uses most of them, publishes
    ``nav/filter``, and its position error stays at the fixes' accuracy while the same node
    without fixes drifts away."""
    from diagnostic_msgs.msg import DiagnosticArray

    from rins_msgs.msg import FilterState

    path = tmp_path / "hil_filter.yaml"
    path.write_text(SCENARIO + FILTER_SETTINGS, encoding="utf-8")
    sc = load_scenario(path)
    states: dict[int, NavState] = {}
    filt: list = []
    diag: dict[str, dict[str, str]] = {}
    ros_node.create_subscription(NavState, "/hilf/nav/state",
                                 lambda m: states.__setitem__(rc.from_time(m.header.stamp), m),
                                 output_qos())
    ros_node.create_subscription(FilterState, "/hilf/nav/filter", filt.append, output_qos())
    ros_node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: diag.update({s.name: diagnostic_values(s) for s in arr.status}), 100)
    env = child_env()
    nav = spawn([NAV_NODE, "--ros-args", "-r", "__ns:=/hilf", "--params-file", str(path)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                cwd=REPO_ROOT)
    peer = spawn([sys.executable, "-m", "rins_testing.hil_peer", "--params", str(path),
                  "--ns", "/hilf", "--fix-rate", "1.0"], stdout=subprocess.PIPE,
                 stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO_ROOT)
    hil = streams(sc, fix_rate_hz=1.0)
    n_fix = hil.fix_ns.shape[0]
    try:
        spin_until(ros_node, lambda: peer.poll() is not None, 240.0, what="the driver")
        assert peer.returncode == 0, peer.stdout.read()

        def fixes(kind: str) -> int:
            return int(diag.get("/hilf/nav", {}).get(kind, -1))

        spin_until(ros_node, lambda: fixes("filter_fixes") + fixes("filter_fixes_dropped")
                   >= n_fix - 1, 60.0, what=lambda: str(diag.get("/hilf/nav")))
        assert fixes("filter_fixes") >= n_fix // 2, diag.get("/hilf/nav")
    finally:
        nav.terminate()
        nav_out = nav.communicate(timeout=30)[0]
    assert nav.returncode == 0, nav_out
    assert filt and filt[-1].n_states == 15
    errs = _errors_of([(s, *rc.nav_state_from_msg(m)[1:]) for s, m in sorted(states.items())],
                      hil.world, int(round(sc.world.epoch_s * 1e9)))
    horiz = np.linalg.norm(errs.position_m[:, :2], axis=1)
    assert horiz[-1] < 3.0, horiz[-1]  # at the fixes' accuracy (1 m per axis)
    free_path = tmp_path / "free.yaml"
    free_path.write_text(SCENARIO, encoding="utf-8")
    free = np.linalg.norm(_grid_reference(free_path).final.position_m[0, :2])
    assert horiz[-1] < 0.5 * free, (horiz[-1], free)


@pytest.mark.parametrize("case", ["stamps jump", "values overflow"])
def test_a_jump_or_a_non_finite_solution_is_an_error_not_an_ok_nan(ros_node, spawn, tmp_path,
                                                                   case):
    """A driver's stamps 0..2 s, then the wall clock (issue 25: NaN position while
    /diagnostics said OK): the jump is refused on one line, /diagnostics is ERROR naming
    it, and no state published is NaN. Values that overflow the navigation (an accelerometer
    reading of 1e300 m/s^2, finite, so not refused as NaN) make the solution non-finite:
    ERROR on /diagnostics, said once."""
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import Imu

    from rins_sim.ros.health import ERROR

    text = SCENARIO.replace("mode: rins", "mode: cins").replace("table_axes: x",
                                                                "table_axes: none")
    text = text.replace("epoch_s: 1000.0", "epoch_s: 0.0")
    path = tmp_path / "jump.yaml"
    path.write_text(text, encoding="utf-8")
    states: list[NavState] = []
    diag: dict[str, tuple[int, str, dict[str, str]]] = {}
    ros_node.create_subscription(NavState, "/jump/nav/state", states.append, output_qos())
    ros_node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: diag.update({s.name: (int.from_bytes(s.level, "little") if isinstance(
            s.level, bytes) else int(s.level), s.message, diagnostic_values(s))
            for s in arr.status}), 100)
    pub = ros_node.create_publisher(Imu, "/jump/imu/data", 1000)
    nav = spawn([NAV_NODE, "--ros-args", "-r", "__ns:=/jump", "--params-file", str(path)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=child_env(),
                cwd=REPO_ROOT)
    want = "jumped" if case == "stamps jump" else "not finite"
    try:
        spin_until(ros_node, lambda: pub.get_subscription_count() > 0, 60.0,
                   what="the node subscribed")
        wall_ns = 1_797_000_000 * 10**9
        if case == "stamps jump":
            samples = [(k * 5_000_000, -9.79) for k in range(401)] + [
                (wall_ns + k * 5_000_000, -9.79) for k in range(200)]
        else:
            samples = [(k * 5_000_000, -9.79 if k < 200 else 1e300) for k in range(401)]
        for stamp, f_z in samples:
            m = Imu()
            m.header.stamp = rc.to_time(stamp)
            m.header.frame_id = FRAME
            m.linear_acceleration.z = f_z
            pub.publish(m)
            spin_until(ros_node, lambda: True, 0.1)
        spin_until(ros_node, lambda: diag.get("/jump/nav", (0,))[0] == ERROR
                   and want in diag["/jump/nav"][1], 60.0,
                   what=lambda: str(diag.get("/jump/nav")))
        if case == "stamps jump":
            spin_until(ros_node, lambda: int(diag["/jump/nav"][2].get("rejected_time_jump",
                                                                      0)) == 200, 30.0,
                       what=lambda: str(diag.get("/jump/nav")))
    finally:
        nav.terminate()
        out = nav.communicate(timeout=30)[0]
    assert "Traceback" not in out
    said = "jumped by" if case == "stamps jump" else "the navigation solution is not finite"
    assert sum(said in ln for ln in out.splitlines()) == 1, out
    if case == "stamps jump":
        assert states and all(np.isfinite([s.latitude, s.longitude, s.height]).all()
                              for s in states)
