"""``rins report --quick``: the produced tables, figures and page (one run per session)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from rins_nav.report import effects, paper_tables, tables
from rins_testing import REPO_ROOT, child_env


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory) -> tuple[Path, float, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("report") / "out"
    t0 = time.perf_counter()
    proc = subprocess.run(["rins", "report", "--quick", "--out", str(out)], env=child_env(),
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    return out, wall, proc


def _table(out: Path, stem: str) -> dict[tuple[str, str, str], dict[str, str]]:
    rows = effects.read_csv((out / f"{stem}.csv").read_text(encoding="utf-8"))
    return {(r["quantity"], r["source"], r["channel"]): r for r in rows}


# The classes that follow from the physics of rotation about x (digest sections 6.1-6.4),
# checked in the paper's open-loop view at a whole number of revolutions.
PHYSICS = [
    ("attitude", "gyro_bias", "E", {"eliminated"}),
    ("attitude", "gyro_bias", "D", {"eliminated"}),
    ("attitude", "gyro_bias", "N", {"no effect"}),  # on the rotation axis: unaffected
    ("attitude", "gyro_scale_factor", "N", {"induced"}),
    ("velocity", "accel_bias", "E", {"eliminated"}),
    ("velocity", "accel_bias", "D", {"eliminated"}),
    *[(q, "accel_scale_factor", ch, {"no effect", "no effect (zero in both)"})
      for q in ("velocity", "position") for ch in "NED"],
    ("velocity", "accel_misalignment", "N", {"eliminated"}),
]


@pytest.mark.parametrize(("quantity", "source", "channel", "allowed"), PHYSICS,
                         ids=[f"{q}-{s}-{c}" for q, s, c, _ in PHYSICS])
def test_open_loop_classification_follows_the_physics(quick_report, quantity, source,
                                                      channel, allowed):
    out, _, _ = quick_report
    row = _table(out, "effects_open_loop")[(quantity, source, channel)]
    assert row["classification"] in allowed, row
    assert row["rule"] in {r[0] for r in effects.RULES}


def test_quick_runs_whole_revolutions(quick_report):
    out, _, _ = quick_report
    summary = json.loads((out / "report.json").read_text())
    assert summary["quick"] is True
    assert summary["duration_s"] % 10.0 == 0.0  # 10 s per revolution: whole revolutions


def test_tables_cover_every_cell_and_explain_every_disagreement(quick_report):
    out, _, _ = quick_report
    for stem in ("effects_open_loop", "effects_full_mechanization",
                 "effects_earth_open_loop", "effects_earth_full_mechanization"):
        tab = _table(out, stem)
        assert len(tab) == 27
        for (q, s, ch), r in tab.items():
            assert r["paper"] == paper_tables.printed_classification(q, s, ch)
            assert r["agrees"] in {"yes", "no"}
            if r["agrees"] == "no":
                assert r["explanation"] and tables.MISSING not in r["explanation"], (stem, r)
        md = (out / f"{stem}.md").read_text(encoding="utf-8")
        assert "R2:" in md and "Table 4" in md and "Table 6" in md


def test_known_disagreements_with_the_printed_tables(quick_report):
    """Where the paper's own equations contradict its tables (digest 8.1), rins sides with
    the equations in the open-loop view."""
    out, _, _ = quick_report
    tab = _table(out, "effects_open_loop")
    assert tab[("position", "accel_bias", "N")]["classification"] == "no effect"
    for ch in "ED":
        r = tab[("position", "accel_bias", ch)]
        assert (r["classification"], r["cins_growth"], r["rins_growth"]) == (
            "reduced", "t^2", "t")
        assert r["agrees"] == "no"
    r = tab[("position", "accel_misalignment", "N")]
    assert (r["classification"], r["rins_growth"]) == ("reduced", "t")
    assert tab[("position", "accel_misalignment", "D")]["classification"] == "induced"


def test_figures_and_page(quick_report):
    out, _, _ = quick_report
    page = (out / "index.html").read_text(encoding="utf-8")
    for n in range(2, 11):
        pngs = list(out.glob(f"fig{n:02d}_*.png"))
        assert len(pngs) == 1, n
        assert pngs[0].stat().st_size > 20_000
        assert pngs[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'src="{pngs[0].name}"' in page
    for name in ("omega_sweep.png", "schemes.png"):
        assert (out / name).stat().st_size > 20_000
        assert f'src="{name}"' in page
    # self-contained: relative links only, nothing fetched from the network
    assert not re.search(r'(src|href)="(https?:)?//', page)
    assert "<table>" in page and "Table 6" in page


def test_sweep_and_schemes(quick_report):
    out, _, _ = quick_report
    summary = json.loads((out / "report.json").read_text())
    sw = summary["sweep"]
    assert sw["slope_induced"] == pytest.approx(1.0, abs=0.25)  # grows with Omega
    assert sw["slope_modulated"] == pytest.approx(-1.0, abs=0.35)  # shrinks as 1/Omega
    assert sw["omega_opt_dps"] > 0.0
    names = [s["scheme"] for s in summary["schemes"]]
    assert names[0].startswith("CINS") and "two-axis" in names and "8-position" in names
    assert all(s["horizontal_position_m"] > 0.0 for s in summary["schemes"])


def test_filter_section(quick_report):
    """Alignment against its closed form where the constant errors dominate the noise, the
    self-calibration contrast CINS / RINS, and the consistency figure."""
    out, _, _ = quick_report
    summary = json.loads((out / "report.json").read_text())
    f = summary["filter"]
    assert (out / "filter.png").stat().st_size > 20_000
    assert 'src="filter.png"' in (out / "index.html").read_text(encoding="utf-8")
    for r in f["alignment"]:
        spread = 4.0 * r["noise_sigma_deg"] + 0.05 * abs(r["theory_heading_deg"])
        assert abs(r["coarse_heading_deg"] - r["theory_heading_deg"]) < spread + 0.05, r
    by = {(r["scheme"].split()[0], r["bias"]): r for r in f["self_calibration"]}
    assert by[("CINS", "ba_x_mps2")]["sigma"] > 0.5 * abs(by[("CINS", "ba_x_mps2")]["true"])
    assert by[("RINS", "ba_x_mps2")]["sigma"] < 0.01 * abs(by[("RINS", "ba_x_mps2")]["true"])
    assert f["consistency"]["inside"] >= 0.9


CHROMIUM = os.environ.get("CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"


@pytest.mark.skipif(not Path(CHROMIUM).exists(),
                    reason="headless Chromium not installed (/usr/bin/chromium absent; "
                    "tools/install_chromium.sh installs Debian's package)")
def test_page_renders_in_headless_chromium(quick_report, tmp_path):
    out, _, _ = quick_report
    shot = tmp_path / "page.png"
    proc = subprocess.run(
        ["bash", str(REPO_ROOT / "tools" / "screenshot_report.sh"), str(out), str(shot),
         "1280x2400"], env=child_env(CHROMIUM=CHROMIUM), capture_output=True, text=True,
        timeout=180)
    assert proc.returncode == 0, proc.stderr
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 50_000  # a rendered page with tables and figures, not a blank one
