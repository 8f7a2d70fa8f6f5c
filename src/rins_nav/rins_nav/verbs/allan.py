"""``rins allan``: Allan deviation of an IMU's axes, its fitted noise terms, a log-log plot.

::

    rins allan BAG [--stack NS | --imu-topic TOPIC] [--out DIR]
    rins allan --params FILE [--set SECTION.NAME=VALUE ...] [--duration S] [--out DIR]

From a bag's ``imu/data`` (the CINS stack when there is one: a turning IMU adds the table's
rate changes; in any recording its ``sensor_msgs/Imu`` topic, ``--imu-topic``) or from a
stationary run of a scenario's IMU (``turntable.scheme: none``, stationary body; only the
IMU samples are generated, no navigation). For every gyro and accelerometer axis: the
overlapping Allan deviation, the fitted white noise (ARW / VRW), bias instability and rate
random walk with their uncertainty (:mod:`rins_nav.core.allan`), and for a simulated IMU the
configured values beside them. Writes ``DIR/allan.png``, ``DIR/allan.json`` and
``DIR/allan_imu.yaml`` (the noise parameters to put into a scenario).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.core import allan
from rins_nav.verbs import paths, scenario_args
from rins_nav.verbs.progress import Progress
from rins_sim.errors import ConfigError
from rins_sim.world.imu_model import (
    DPH_TO_RPS,
    DPHPSH_TO_RPSPSS,
    DPSH_TO_RPSS,
    MPS2PSH_TO_MPS2PSS,
    MPSPH_TO_MPSSS,
    NoiseModel,
)
from rins_sim.world.scenario import Scenario, format_value, load_scenario

DEFAULT_DURATION_S = 4 * 3600.0
"""Length of the simulated stationary record: long enough for the rate random walk."""
AXES = ("x", "y", "z")
# (kind, SI -> scenario unit of N, of B, of K; scenario parameter names)
UNITS = {
    "gyro": {"white": (1.0 / DPSH_TO_RPSS, "deg/sqrt(h)", "gyro_arw_dpsh"),
             "gm_sigma": (1.0 / DPH_TO_RPS, "deg/h", "gyro_bias_instability_dph"),
             "gm_corr_time_s": (1.0, "s", "gyro_bias_corr_time_s"),
             "rrw": (1.0 / DPHPSH_TO_RPSPSS, "deg/h/sqrt(h)", "gyro_rrw_dphpsh"),
             "bias_instability": (1.0 / DPH_TO_RPS, "deg/h", None)},
    "accel": {"white": (1.0 / MPSPH_TO_MPSSS, "m/s/sqrt(h)", "accel_vrw_mpsph"),
              "gm_sigma": (1.0, "m/s^2", "accel_bias_instability_mps2"),
              "gm_corr_time_s": (1.0, "s", "accel_bias_corr_time_s"),
              "rrw": (1.0 / MPS2PSH_TO_MPS2PSS, "m/s^2/sqrt(h)", "accel_rrw_mps2psh"),
              "bias_instability": (1.0, "m/s^2", None)},
}
"""Per term: SI -> scenario unit factor, unit, scenario parameter (None: not one)."""
TERMS = ("white", "gm_sigma", "gm_corr_time_s", "rrw", "bias_instability")
SHOWN = {"white": "white", "gm_sigma": "GM sigma", "gm_corr_time_s": "GM T",
         "rrw": "RRW", "bias_instability": "B (floor/0.664)"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``rins allan``."""
    parser.add_argument("bag", nargs="?", metavar="BAG", help="a rins bag directory")
    parser.add_argument("--params", action="append", metavar="FILE",
                        help="simulate the IMU of this scenario instead (repeatable)")
    scenario_args.add_scenario_arguments(parser, "imu.gyro_arw_dpsh=0.15")
    parser.add_argument("--stack", metavar="NS", help="bag stack namespace (default: /cins "
                        "when present, else the first)")
    parser.add_argument("--imu-topic", metavar="TOPIC",
                        help="any sensor_msgs/Imu topic of the bag (default: the stack's "
                             "imu/data, else the bag's only Imu topic)")
    parser.add_argument("--out", default="runs/allan", metavar="DIR",
                        help="output directory (default runs/allan)")
    parser.add_argument("--no-progress", action="store_true",
                        help="do not show the progress bar")


def stationary_scenario(sc: Scenario) -> Scenario:
    """The scenario's IMU fixed to a stationary body (what an Allan record is made on)."""
    return sc.with_overrides(["turntable.scheme=none", "turntable.start_angle_deg=0.0",
                              "shared.trajectory=stationary", "nav.mode=cins"])


def simulate_record(sc: Scenario, progress: Any = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Stationary IMU samples of a scenario: ``omega_is_s``, ``f_s`` (n, 3), ``dt_s``."""
    from rins_sim.world.simulate import ImuStream

    stream = ImuStream(sc)
    n = stream.n_total
    w = np.empty((n, 3))
    f = np.empty((n, 3))
    done = 0
    while done < n:
        m = min(200_000, n - done)
        s = stream.next(m)
        w[done:done + m], f[done:done + m] = s.omega_is_s, s.f_s
        done += m
        if progress is not None:
            progress(done, n, "")
    return w, f, stream.dt_s


JITTER_MAX = 0.2
"""Largest step between two IMU stamps off the median step (fraction) of a bag's record: a
driver's host-side stamps jitter by a few percent around a regular sampling clock; a
dropped sample (a step of two) is refused."""


def bag_record(path: str, stack: str | None, topic: str | None = None
               ) -> tuple[np.ndarray, np.ndarray, float, str]:
    """IMU samples of a bag: ``omega_is_s``, ``f_s``, ``dt_s``, the topic read.

    ``topic``: any ``sensor_msgs/Imu`` topic; else the stack's ``imu/data`` (rins bags),
    else the bag's only ``sensor_msgs/Imu`` topic (any recording).
    """
    from rins_nav.bag.reader import (
        choose_stacks,
        open_bag,
        read_imu,
        stack_namespaces,
        topic_in,
        topics_of_type,
    )

    bag = open_bag(path)
    try:
        if topic is None and not stack and not stack_namespaces(bag):
            imus = topics_of_type(bag, "sensor_msgs/msg/Imu")
            if len(imus) != 1:
                raise ConfigError(f"{path}: {len(imus)} sensor_msgs/Imu topics"
                                  + (f" ({', '.join(imus)}): choose one with --imu-topic"
                                     if imus else f"; the bag has {', '.join(bag.topics)}"))
            topic = imus[0]
        if topic is None:
            have = choose_stacks(bag, [stack] if stack else None)
            ns = stack if stack else ("/cins" if "/cins" in have else have[0])
            topic = topic_in(choose_stacks(bag, [ns])[0], "imu/data")
        imu = read_imu(bag, topic)
    finally:
        bag.close()
    d = np.diff(imu.t_ns)
    if d.size < 8:
        raise ConfigError(f"{path}: {imu.t_ns.size} IMU samples on {topic}; an Allan "
                          "deviation needs at least 9")
    dt_ns = float(np.median(d))
    if np.any(np.abs(d - dt_ns) > JITTER_MAX * dt_ns):
        raise ConfigError(f"{path}: the stamps of {topic} are not evenly spaced (steps from "
                          f"{d.min()} to {d.max()} ns, median {dt_ns:.0f}); an Allan deviation "
                          f"needs a regular record without dropped samples (steps within "
                          f"{100 * JITTER_MAX:g} % of the median)")
    return imu.omega_is_s, imu.f_s, dt_ns * 1e-9, topic


def noise_args(sc: Scenario, kind: str) -> tuple[float, float, float, float]:
    """``(white, gm_sigma, gm_tau_s, rrw)`` of a scenario's gyros or accelerometers, SI."""
    nz = NoiseModel.from_config(sc.imu)
    if kind == "gyro":
        return nz.gyro_arw_rpss, nz.gyro_gm_sigma_rps, nz.gyro_gm_tau_s, nz.gyro_rrw_rpsps
    return nz.accel_vrw_mpsss, nz.accel_gm_sigma_mps2, nz.accel_gm_tau_s, nz.accel_rrw_mps2ps


def configured(sc: Scenario, res: dict[str, Any]) -> dict[str, dict[str, float]]:
    """What the fit should find for a simulated IMU, per kind, SI."""
    return {kind: allan.configured_terms(*noise_args(sc, kind), res[kind][0][0].tau_s)
            for kind in ("gyro", "accel")}


def analyse(w: np.ndarray, f: np.ndarray, dt_s: float
            ) -> dict[str, list[tuple[allan.AllanCurve, allan.NoiseTerms]]]:
    """Allan curve and fitted terms of each axis, ``{"gyro": [x, y, z], "accel": [...]}``."""
    out = {}
    for kind, data in (("gyro", w), ("accel", f)):
        rows = []
        for i in range(3):
            c = allan.overlapping_adev(data[:, i], dt_s)
            rows.append((c, allan.fit_noise_terms(c)))
        out[kind] = rows
    return out


def _figure(res: dict[str, Any], conf: dict[str, Any] | None, sc: Scenario | None,
            title: str, path: Path) -> None:
    from rins_nav.report import style

    plt = style.plt
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.0), dpi=style.DPI)
    scale = {"gyro": (1.0 / DPH_TO_RPS, "deg/h"), "accel": (1.0, "m/s^2")}
    colors = ("tab:blue", "tab:orange", "tab:green")
    for ax, kind in zip(axes, ("gyro", "accel"), strict=True):
        s, unit = scale[kind]
        for i, (c, t) in enumerate(res[kind]):
            ax.loglog(c.tau_s, c.adev * s, color=colors[i], lw=1.2,
                      label=f"{kind} {AXES[i]}")
            ax.loglog(c.tau_s, np.sqrt(t.avar(c.tau_s)) * s, color=colors[i], lw=0.9,
                      ls="--")
        c0, t0 = res[kind][0]
        tau = c0.tau_s
        ax.loglog(tau, t0.white / np.sqrt(tau) * s, color="grey", lw=0.7, ls=":",
                  label="fitted slope -1/2 (x)")
        if t0.rrw > 0.0:
            ax.loglog(tau, t0.rrw * np.sqrt(tau / 3.0) * s, color="grey", lw=0.7, ls="-.",
                      label="fitted slope +1/2 (x)")
        if conf is not None and sc is not None:
            args = noise_args(sc, kind)
            ax.loglog(tau, np.sqrt(allan.configured_avar(tau, *args)) * s, color="black",
                      lw=1.0, ls=(0, (1, 2)), label="configured")
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel(f"Allan deviation [{unit}]")
        ax.set_title(f"{kind}: solid measured, dashed fitted model", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    style.save(fig, path)


def report(res: dict[str, Any], conf: dict[str, Any] | None) -> dict[str, Any]:
    """Fitted (and configured) values per kind and axis, in the scenario's units."""
    out: dict[str, Any] = {}
    for kind, rows in res.items():
        axes_out = []
        for i, (_c, t) in enumerate(rows):
            entry: dict[str, Any] = {
                "axis": AXES[i], "tau_min_s": t.tau_min_s,
                "fit": {"ratio": t.fit_ratio, "reduced_chi2": t.reduced_chi2,
                        "poor": t.poor_fit},
                "unresolved": dict(t.unresolved),
                "gm_resolvable_s": list(t.gm_resolvable_s)}
            for term in TERMS:
                k, unit, _ = UNITS[kind][term]
                sig = getattr(t, f"{term}_sigma", None)
                entry[term] = {"value": getattr(t, term) * k,
                               "sigma": None if sig is None else sig * k, "unit": unit}
                if conf is not None:
                    entry[term]["configured"] = conf[kind][term] * k
            axes_out.append(entry)
        out[kind] = axes_out
    return out


#: The fitted terms of :data:`TERMS` that each noise term of the fit decides.
TERM_GROUPS = {"white": ("white",), "gm": ("gm_sigma", "gm_corr_time_s"), "rrw": ("rrw",)}


def imu_yaml(rep: dict[str, Any]) -> str:
    """The fitted noise as an ``imu`` section (axis means; the model has one per kind).

    A term that the record does not support on some axis (``unresolved``) is not written:
    a comment says why, and the scenario keeps its own value (a 5 s record "fitted" a
    Gauss-Markov bias of 75 deg/h and 5 ms, or 0 and 0, against 2 deg/h and 100 s).
    A poor fit is said at the top.
    """
    lines = ["# Noise parameters fitted by rins allan (mean of the three axes): white noise,",
             "# Gauss-Markov bias (sigma, correlation time), rate random walk."]
    for kind in ("gyro", "accel"):
        poor = [a for a in rep[kind] if a["fit"]["poor"]]
        if poor:
            worst = max(a["fit"]["ratio"] for a in poor)
            lines.append(f"# POOR FIT ({kind} {', '.join(a['axis'] for a in poor)}): the model "
                         f"misses the measured curve by up to {worst:.2g}x; check allan.png")
    lines += ["/**/imu:", "  ros__parameters:"]
    for kind in ("gyro", "accel"):
        for group, terms in TERM_GROUPS.items():
            why = [f"{a['axis']}: {a['unresolved'][group]}" for a in rep[kind]
                   if group in a["unresolved"]]
            for term in terms:
                name = UNITS[kind][term][2]
                if name is None:
                    continue
                if why:
                    lines.append(f"    # {name}: not written, unresolved ({why[0]})")
                    continue
                v = float(np.mean([a[term]["value"] for a in rep[kind]]))
                lines.append(f"    {name}: {format_value(float(f'{v:.4g}'))}")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """Run ``rins allan``; returns 0.

    Raises
    ------
    ConfigError, BagError
        For a bad scenario or bag, or neither / both of BAG and --params.
    """
    if (args.bag is None) == (args.params is None):
        raise ConfigError("give either a BAG or --params FILE (not both, not neither)")
    out = paths.output_dir(args.out, "--out")
    sc = None
    bar = Progress("rins allan", enabled=not args.no_progress, unit="samples")
    if args.params is not None:
        overrides = scenario_args.scenario_overrides(args)
        if args.duration is None:
            overrides.insert(0, f"shared.duration_s={format_value(DEFAULT_DURATION_S)}")
        sc = stationary_scenario(load_scenario(args.params, overrides))
        try:
            w, f, dt = simulate_record(sc, bar.update)
        finally:
            bar.close()
        source = f"{', '.join(args.params)} (stationary, {sc.world.duration_s:g} s)"
    else:
        if args.overrides or args.duration is not None:
            raise ConfigError("--set and --duration apply to --params only")
        w, f, dt, topic = bag_record(args.bag, args.stack, args.imu_topic)
        source = f"{args.bag} {topic}"
    if w.shape[0] < allan.MIN_SAMPLES:
        what = (f"--duration {sc.world.duration_s:g}" if sc is not None else str(args.bag))
        raise ConfigError(f"{what}: the record has {w.shape[0]} samples "
                          f"({w.shape[0] * dt:g} s at {1.0 / dt:g} Hz); fitting the noise "
                          f"terms needs at least {allan.MIN_SAMPLES} "
                          f"({allan.MIN_SAMPLES * dt:g} s)")
    res = analyse(w, f, dt)
    conf = configured(sc, res) if sc is not None else None
    rep = report(res, conf)
    try:
        out.mkdir(parents=True, exist_ok=True)
        _figure(res, conf, sc, f"Allan deviation: {source}", out / "allan.png")
        (out / "allan.json").write_text(json.dumps(
            {"source": source, "dt_s": dt, "samples": int(w.shape[0]), "axes": rep,
             "curves": {k: [{"tau_s": c.tau_s.tolist(), "adev": c.adev.tolist()}
                            for c, _ in v] for k, v in res.items()}}, indent=1) + "\n",
            encoding="utf-8")
        (out / "allan_imu.yaml").write_text(imu_yaml(rep), encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    print(f"rins allan: {source}, {w.shape[0]} samples at {1.0 / dt:g} Hz")
    for kind in ("gyro", "accel"):
        for a in rep[kind]:
            cells = []
            for term in TERMS:
                e = a[term]
                conf_txt = (f" (configured {e['configured']:.3g})" if "configured" in e
                            else "")
                pm = "" if e["sigma"] is None else f" +/- {e['sigma']:.2g}"
                cells.append(f"{SHOWN[term]} {e['value']:.3g}{pm} {e['unit']}{conf_txt}")
            print(f"  {kind} {a['axis']}: " + "; ".join(cells))
            fit = a["fit"]
            print(f"    fit: the model within {fit['ratio']:.2g}x of the curve"
                  + (" (POOR FIT: the model does not describe this record)"
                     if fit["poor"] else ""))
            for group, why in a["unresolved"].items():
                print(f"    unresolved {group}: {why}")
    print(f"wrote {out / 'allan.png'}, allan.json, allan_imu.yaml")
    if not all(math.isfinite(a["white"]["value"]) for k in rep for a in rep[k]):
        return 1
    return 0
