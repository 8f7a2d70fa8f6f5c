"""The report's ``index.html``: one self-contained page.

Inline CSS, no scripts, no network; the figures by relative links to the PNGs beside it,
the effect tables inline.
"""

from __future__ import annotations

import html as _html
import math
from collections.abc import Mapping, Sequence
from typing import Any

from rins_nav.report.effects import EffectRow, base_class
from rins_nav.report.paper_tables import CHANNELS, SOURCES, TABLES

CLASS_COLORS: dict[str, str] = {
    "eliminated": "#b7e1b0", "reduced": "#dcefc9", "no effect": "#eeeeee",
    "increased": "#ffd8a8", "induced": "#f7b0a8",
}
"""Cell background per class (the paper's vocabulary)."""

CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif; margin: 0;
       color: #222; background: #fafafa; }
main { max-width: 1250px; margin: 0 auto; padding: 1em 2em 4em; background: #fff; }
h1 { font-size: 1.7em; margin-bottom: .2em; }
h2 { border-bottom: 2px solid #ddd; padding-bottom: .2em; margin-top: 2em; }
h3 { margin-top: 1.5em; }
table { border-collapse: collapse; margin: .6em 0 1em; font-size: .86em; }
th, td { border: 1px solid #ccc; padding: .25em .5em; vertical-align: top; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.disagree { outline: 2px solid #c0392b; outline-offset: -2px; }
.small { font-size: .85em; color: #555; }
figure { margin: 1em 0 2em; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #333; margin-top: .3em; }
nav.toc a { margin-right: 1em; }
.legend span { display: inline-block; padding: .1em .6em; margin-right: .4em;
               border: 1px solid #ccc; }
.note { font-size: .85em; color: #333; max-width: 70em; }
"""


def esc(x: object) -> str:
    """HTML-escape a value."""
    return _html.escape(str(x), quote=True)


def _fmt(x: float, scale: float = 1.0) -> str:
    if x is None or not math.isfinite(x):
        return "&ndash;"
    v = x / scale
    return "0" if v == 0.0 else f"{v:.3g}"


def _class_cell(cls: str, extra: str = "", title: str = "") -> str:
    color = CLASS_COLORS.get(base_class(cls), "#fff")
    t = f' title="{esc(title)}"' if title else ""
    return f'<td style="background:{color}"{t}{extra}>{esc(cls)}</td>'


def overview_table(rows_by_view: Mapping[str, Sequence[EffectRow]]) -> str:
    """Compact matrix: each cell of Tables 4-6, the paper's print and rins's classes."""
    views = list(rows_by_view)
    idx = {v: {(r.table, r.source, r.channel): r for r in rows_by_view[v]} for v in views}
    head = ("<tr><th>table</th><th>error source</th><th>ch</th><th>paper printed</th>"
            + "".join(f"<th>rins: {esc(v)}</th>" for v in views) + "</tr>")
    body = []
    for table, (quantity, sources) in TABLES.items():
        for source in sources:
            for ch in CHANNELS:
                first = idx[views[0]][(table, source, ch)]
                cells = [f"<td>{table} ({esc(quantity)})</td>",
                         f"<td>{esc(SOURCES[source])}</td>", f"<td>{ch}</td>",
                         _class_cell(first.paper or "-")]
                for v in views:
                    r = idx[v][(table, source, ch)]
                    extra = "" if r.agrees else ' class="disagree"'
                    cells.append(_class_cell(r.classification, extra, r.explanation))
                body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>{head}{''.join(body)}</table>"


def effect_table(rows: Sequence[EffectRow]) -> str:
    """The detailed table of one view: values, growth, class, rule, print, explanation."""
    out = []
    for table, (quantity, _) in TABLES.items():
        grp = [r for r in rows if r.table == table]
        if not grp:
            continue
        unit = grp[0].unit
        out.append(f"<h4>Table {table}: {esc(quantity)} error [{esc(unit)}] at T</h4>")
        out.append(
            "<table><tr><th>error source</th><th>ch</th><th>CINS(T)</th><th>RINS(T)</th>"
            "<th>RINS/CINS</th><th>growth CINS &rarr; RINS</th><th>rins</th><th>rule</th>"
            "<th>paper printed</th><th>closed form CINS / RINS</th>"
            "<th>paper's printed eq. CINS / RINS</th><th>why it differs / note</th></tr>")
        for r in grp:
            e = r.effect
            s = r.scale
            agree = "" if r.agrees else ' class="disagree"'
            out.append(
                "<tr>"
                f"<td>{esc(SOURCES[r.source])}</td><td>{r.channel}</td>"
                f'<td class="num">{_fmt(e.cins_end, s)}</td>'
                f'<td class="num">{_fmt(e.rins_end, s)}</td>'
                f'<td class="num">{_fmt(e.ratio)}</td>'
                f"<td>{esc(e.cins_growth)} &rarr; {esc(e.rins_growth)}</td>"
                + _class_cell(e.classification, agree) +
                f"<td>{esc(e.rule)}</td>" + _class_cell(r.paper or "-") +
                f'<td class="num">{_fmt(r.closed_cins, s)} / {_fmt(r.closed_rins, s)}</td>'
                f'<td class="num">{_fmt(r.printed_cins, s)} / {_fmt(r.printed_rins, s)}</td>'
                f'<td class="note">{esc(r.explanation)}</td>'
                "</tr>")
        out.append("</table>")
    return "\n".join(out)


def _figure(f: Mapping[str, str]) -> str:
    return (f'<figure id="{esc(f["file"])}"><img src="{esc(f["file"])}" '
            f'alt="{esc(f["caption"])}" loading="lazy">'
            f"<figcaption><b>Fig. {esc(f['number'])}.</b> {esc(f['caption'])}. "
            f"<span class='small'>The paper: {esc(f['text'])}</span></figcaption></figure>")


def md_blocks_to_html(lines: list[str]) -> list[str]:
    """A section's Markdown as HTML: ``### `` headings, ``- `` paragraphs, pipe tables."""
    parts: list[str] = []
    chunk: list[str] = []
    for ln in lines:
        if ln.startswith("### ") or ln.startswith("- "):
            if chunk:
                parts.append(_md_table_to_html("\n".join(chunk)))
                chunk = []
            parts.append(f"<h3>{esc(ln[4:])}</h3>" if ln.startswith("### ")
                         else f"<p>{esc(ln[2:])}</p>")
        elif ln.strip():
            chunk.append(ln)
    if chunk:
        parts.append(_md_table_to_html("\n".join(chunk)))
    return parts


def _md_table_to_html(md: str) -> str:
    """The simple pipe tables of the sweep summary, as HTML (plus trailing paragraphs)."""
    lines = [ln for ln in md.splitlines()]
    out, rows, paras = [], [], []
    for ln in lines:
        if ln.startswith("|"):
            cells = [c.strip() for c in ln.strip("|").split("|")]
            if all(set(c) <= set("-") for c in cells):
                continue
            rows.append(cells)
        elif ln.strip():
            paras.append(ln)
    if rows:
        out.append("<table>")
        out.append("<tr>" + "".join(f"<th>{esc(c)}</th>" for c in rows[0]) + "</tr>")
        for r in rows[1:]:
            out.append("<tr>" + "".join(f'<td class="num">{esc(c)}</td>' for c in r)
                       + "</tr>")
        out.append("</table>")
    out += [f"<p>{esc(p)}</p>" for p in paras]
    return "\n".join(out)


def render(*, summary: Mapping[str, Any], rows: Mapping[tuple[str, str], Sequence[EffectRow]],
           figs: Sequence[Mapping[str, str]], table_files: Mapping[tuple[str, str], str],
           earth_label: Mapping[str, str], sweep_md: str,
           schemes: Sequence[Mapping[str, Any]], rule_text: str, long_html: str = "",
           filter_html: str = "") -> str:
    """The whole page.

    Parameters
    ----------
    summary : mapping
        The report summary (settings, timings, sweep fit).
    rows : mapping
        ``(group, view) -> rows`` of the effect tables (groups ``paper`` and ``earth``).
    figs : sequence of mapping
        ``group, number, file, caption, text`` of each paper figure drawn.
    table_files : mapping
        ``(group, view) -> file stem`` of the CSV/Markdown tables.
    earth_label : mapping
        ``group -> description`` of the Earth model.
    sweep_md : str
        The sweep's Markdown summary.
    schemes : sequence of mapping
        One record per rotation scheme.
    rule_text : str
        The classification rules.
    long_html : str
        The long-endurance section (:mod:`rins_nav.report.long`), or "" for none.
    filter_html : str
        The filter section (:mod:`rins_nav.report.filter`), or "" for none.
    """
    fit = summary["sweep"]
    dur = summary["duration_s"]
    views = ("open-loop", "full mechanization")

    def links(group: str) -> str:
        return " ".join(
            f'<a href="{esc(table_files[(group, v)])}.csv">{esc(v)} CSV</a> '
            f'<a href="{esc(table_files[(group, v)])}.md">(Markdown)</a>' for v in views)

    legend = "".join(f'<span style="background:{c}">{esc(k)}</span>'
                     for k, c in CLASS_COLORS.items())
    n_dis = summary["disagreements"]
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>rins report: what rotating the IMU removes and induces</title>",
        f"<style>{CSS}</style></head><body><main>",
        "<h1>rins report: which errors does rotating the IMU remove, which does it induce, "
        "and how much</h1>",
        f"<p class='small'>Runs of {dur:g} s"
        f"{' (--quick)' if summary['quick'] else ''}, table rate "
        f"{summary['table_rate_dps']:g} deg/s about sensor x (North), 200 Hz IMU, "
        f"{summary['runs']} runs in {summary['runs_wall_s']:.1f} s "
        f"(report {summary['wall_s']:.1f} s). Reference: Mozafari &amp; Mohammadkarimi, "
        "AERO 2023, figures 2-10 and Tables 4-6.</p>",
        '<nav class="toc"><a href="#overview">Overview</a><a href="#figures">Figures 2-10</a>'
        '<a href="#tables">Effect tables</a><a href="#earth">Earth rotation on</a>'
        '<a href="#sweep">Table-rate sweep</a><a href="#schemes">Rotation schemes</a>'
        + ('<a href="#long">Long endurance</a>' if long_html else "")
        + ('<a href="#filter">Filter</a>' if filter_html else "")
        + '<a href="#rules">Rules</a></nav>',
        '<h2 id="overview">Overview: the paper\'s Tables 4-6 against rins</h2>',
        "<p>Each error class is injected alone into a stationary, level, north-pointing IMU "
        "(the paper's cases, <code>config/paper/</code>), navigated as a CINS and as a RINS, "
        "and compared at the end of the run (a whole number of revolutions). "
        "<b>open-loop</b> is the paper's own model: the sensor errors projected into the "
        "navigation frame and integrated, no error dynamics. <b>full mechanization</b> is "
        "the strapdown navigation, with the gravity, Schuler and vertical-channel couplings. "
        "A red outline marks a cell where rins disagrees with the printed table; hover it "
        "(or see the detailed tables) for the reason.</p>",
        f"<p class='legend'>{legend}</p>",
        "<h3>Earth rotation off (as in the paper's simulations)</h3>",
        f"<p class='small'>Disagreements with the print: open-loop "
        f"{n_dis[table_files[('paper', 'open-loop')]]}, full mechanization "
        f"{n_dis[table_files[('paper', 'full mechanization')]]} of 27 cells.</p>",
        overview_table({v: rows[("paper", v)] for v in views}),
        '<h2 id="figures">The paper\'s figures 2-10, reproduced</h2>',
        "<p>Left CINS (blue), right RINS (red); thin line: the open-loop view, wide pale "
        "line: the full mechanization, dashed black: the derived closed form "
        "(<code>rins_nav.core.closed_forms</code>). The title of each RINS panel gives the "
        "classification at the end time in both views.</p>",
    ]
    parts += [_figure(f) for f in figs if f["group"] == "paper"]
    parts.append('<h2 id="tables">Effect tables 4-6 (detailed)</h2>')
    parts.append("<p class='small'>End values at T; closed form = the digest's derived "
                 "section-3 result for the same coefficients; printed eq. = the paper's "
                 "equation as printed, evaluated for the same coefficients. " + links("paper")
                 + "</p>")
    for v in views:
        parts.append(f"<h3>{esc(v)}, {esc(earth_label['paper'])}</h3>")
        parts.append(effect_table(rows[("paper", v)]))
    parts.append('<h2 id="earth">Beyond the paper: Earth rotation on</h2>')
    parts.append(
        f"<p>The same IMU cases with Earth rotation on, {esc(earth_label['earth'])}. The "
        "paper's analysis has Earth-rate terms (eqs. 32-33, 45-46) that its simulations "
        "switched off; several of them are printed wrong. Here the gyros sense the Earth "
        "rate, so the scale factor and misalignment give CINS errors, and the full "
        "mechanization adds the Earth-rate coupling. " + links("earth") + "</p>")
    parts.append(overview_table({v: rows[("earth", v)] for v in views}))
    parts += [_figure(f) for f in figs if f["group"] == "earth"]
    for v in views:
        parts.append(f"<h3>{esc(v)}, {esc(earth_label['earth'])}</h3>")
        parts.append(effect_table(rows[("earth", v)]))
    parts += [
        '<h2 id="sweep">Beyond the paper: the table-rate trade-off</h2>',
        "<p>Rotation about x on the realistic MEMS preset (ADIS16465-1, "
        "<code>config/presets/</code>), Earth rotation on, full mechanization. The gyro "
        "scale factor of the rotation axis turns the table rate into an attitude drift "
        "<i>k<sub>gx</sub>&Omega;</i> that grows with &Omega; (red); the biases across "
        "the axis are modulated and leave a residual that shrinks as 1/&Omega; (green); "
        "the biases along the axis are not modulated at all (grey); the whole preset "
        "(purple) has all of them, misalignments and noise. "
        f"Each rate is a whole number of revolutions in {dur:g} s; dotted lines: CINS.</p>",
        '<figure><img src="omega_sweep.png" alt="Omega sweep"></figure>',
        _md_table_to_html(sweep_md),
        f"<p><b>Trade-off:</b> a&Omega; + b/&Omega; is smallest at &Omega;* = "
        f"{fit['omega_opt_dps']:.3g} deg/s; the measured laws are &Omega;^"
        f"{fit['slope_induced']:.2f} and &Omega;^{fit['slope_modulated']:.2f}. For the whole "
        f"preset the rotation-axis bias sets a floor ({fit['axis_floor_m']:.3g} m) that the "
        f"induced error reaches at about {fit['omega_knee_dps']:.2g} deg/s; the preset is "
        f"best at the slowest rates of the sweep ({fit['preset_best_dps']:.3g} deg/s, "
        f"{fit['preset_best_m']:.3g} m against {fit['preset_cins_m']:.3g} m for CINS).</p>",
        '<h2 id="schemes">Beyond the paper: rotation schemes side by side</h2>',
        "<p>The preset with Earth rotation on, each scheme at the same table rate, "
        "horizontal position error and attitude error at the end of the run "
        f"({dur / 60:g} min), full mechanization.</p>",
        '<figure><img src="schemes.png" alt="rotation schemes"></figure>',
        "<table><tr><th>scheme</th><th>horizontal position error [m]</th>"
        "<th>attitude error [deg]</th><th>largest attitude error [deg]</th>"
        "<th>open-loop position [m]</th><th>open-loop attitude [deg]</th></tr>",
    ]
    for s in schemes:
        parts.append(
            f"<tr><td>{esc(s['scheme'])}</td>"
            f'<td class="num">{_fmt(s["horizontal_position_m"])}</td>'
            f'<td class="num">{_fmt(s["attitude_deg"])}</td>'
            f'<td class="num">{_fmt(s["max_attitude_deg"])}</td>'
            f'<td class="num">{_fmt(s["open_loop_horizontal_position_m"])}</td>'
            f'<td class="num">{_fmt(s["open_loop_attitude_deg"])}</td></tr>')
    parts.append("</table>")
    if long_html:
        parts.append(long_html)
    if filter_html:
        parts.append(filter_html)
    parts += [
        '<h2 id="rules">Classification rules and growth fit</h2>',
        f"<p class='note'>{esc(rule_text)}</p>",
        "<p class='small'>Files: <a href='schemes.csv'>schemes.csv</a>, "
        "<a href='omega_sweep.csv'>omega_sweep.csv</a>, <a href='report.json'>report.json"
        "</a>.</p>",
        "</main></body></html>",
    ]
    return "\n".join(parts) + "\n"
