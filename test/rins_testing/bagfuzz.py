"""Bag fuzzing: damaged copies of a clean bag, and the property every damaged bag must meet.

A case is one mutation of one file of a clean bag (the ``.mcap`` mostly, sometimes
``metadata.yaml`` or ``scenario.yaml``): a random byte flipped (one to three bytes), the
file truncated at a random offset, or one to sixteen random bytes inserted. For each case
``rins bag info --json`` and ``rins replay --offline`` run in process
(:func:`rins_nav.cli.main`, output captured, a wall-clock alarm against hangs). The
property: each exits 0 with exactly the clean bag's result (info's JSON but for the file
size; replay's ``errors.csv`` byte for byte), or exits 2 with a one-line
``rins <verb>: error: ...`` message; never a traceback, a hang, another exit status or a
different answer with exit 0. Seeded (:class:`random.Random`), so a failing case replays.

Used by ``test/bags/test_bag_fuzz.py`` (bounded for CI) and
``benchmarks/bench_bag_fuzz.py`` (a larger run).
"""

from __future__ import annotations

import contextlib
import io
import json
import random
import shutil
import signal
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: Files of a bag that are damaged, and how often (the MCAP holds nearly everything).
TARGETS: tuple[tuple[str, float], ...] = ((".mcap", 0.8), ("metadata.yaml", 0.1),
                                          ("scenario.yaml", 0.1))
KINDS: tuple[str, ...] = ("flip", "truncate", "insert")
#: A command running longer than this is a hang [s].
HANG_S = 60.0


class Hang(Exception):
    """A command ran past :data:`HANG_S`."""


def run_cli(argv: Sequence[str], hang_s: float = HANG_S) -> tuple[int, str, str]:
    """``rins ARGV`` in process: exit status, stdout, stderr (a traceback is in stderr)."""
    import traceback

    from rins_nav.cli import main

    out, err = io.StringIO(), io.StringIO()

    def alarm(_sig: int, _frame: object) -> None:
        raise Hang(f"rins {' '.join(argv)}: still running after {hang_s} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, hang_s)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(list(argv))
            except Hang:
                raise
            except BaseException:  # noqa: BLE001  (what the user would see: a traceback)
                err.write(traceback.format_exc())
                status = 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return status, out.getvalue(), err.getvalue()


def info_result(stdout: str) -> dict:
    """``rins bag info --json`` output without what differs between copies of a bag."""
    info = json.loads(stdout)
    info.pop("path", None)
    info.pop("size_bytes", None)
    return info


@dataclass
class Reference:
    """The clean bag's results."""

    info: dict
    errors_csv: dict[str, bytes]


def errors_files(out: Path) -> dict[str, bytes]:
    """Every ``errors.csv`` under a replay's output directory, by relative path."""
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("errors.csv"))}


def reference(bag: Path, work: Path) -> Reference:
    """Results of the clean bag (both commands must succeed)."""
    status, out, err = run_cli(["bag", "info", str(bag), "--json"])
    assert status == 0, err
    dest = work / "reference"
    status, _, err = run_cli(["replay", str(bag), "--offline", "--out", str(dest),
                              "--no-plot"])
    assert status == 0, err
    return Reference(info_result(out), errors_files(dest))


def mutate(data: bytes, kind: str, rng: random.Random) -> tuple[bytes, str]:
    """One damaged copy of a file's bytes, and what was done."""
    n = len(data)
    if kind == "flip":
        buf = bytearray(data)
        where = sorted(rng.randrange(n) for _ in range(rng.choice((1, 1, 2, 3))))
        for i in where:
            buf[i] ^= rng.randrange(1, 256)
        return bytes(buf), f"flip at {where}"
    if kind == "truncate":
        at = rng.randrange(n)
        return data[:at], f"truncate to {at} of {n} bytes"
    at = rng.randrange(n + 1)
    extra = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    return data[:at] + extra + data[at:], f"insert {len(extra)} bytes at {at}"


@dataclass
class Outcome:
    """Counts of a fuzz run.

    Attributes
    ----------
    cases : int
        Damaged bags tried.
    outcomes : Counter
        ``(command, outcome)`` -> count; outcome ``same`` (exit 0, the clean result) or
        ``refused`` (exit 2, one line), else a violation: ``traceback``, ``hang``,
        ``different`` (exit 0, another result), ``bad-message`` (exit 2, not one line),
        ``exit N``.
    violations : list of str
        Each violation with its case (seed, file, mutation) and the output.
    messages : Counter
        The refusal messages' kinds (text after the file name), for the report.
    """

    cases: int = 0
    outcomes: Counter = field(default_factory=Counter)
    violations: list[str] = field(default_factory=list)
    messages: Counter = field(default_factory=Counter)

    @property
    def tracebacks(self) -> int:
        """Violations that were tracebacks."""
        return sum(n for (_, o), n in self.outcomes.items() if o == "traceback")

    def summary(self) -> str:
        """One line per command: cases tried and outcomes."""
        lines = [f"cases tried {self.cases}, tracebacks {self.tracebacks}, "
                 f"violations {len(self.violations)}"]
        for command in ("info", "replay"):
            got = {o: n for (c, o), n in sorted(self.outcomes.items()) if c == command}
            lines.append(f"  {command}: " + ", ".join(f"{o} {n}" for o, n in got.items()))
        return "\n".join(lines)


def _judge(command: str, status: int, err: str, same: bool) -> str:
    if "Traceback" in err:
        return "traceback"
    if status == 0:
        return "same" if same else "different"
    if status == 2:
        lines = err.strip().splitlines()
        ok = len(lines) == 1 and lines[0].startswith(f"rins {command}: error: ")
        return "refused" if ok else "bad-message"
    return f"exit {status}"


def _kind_of(message: str) -> str:
    """A refusal without its file, numbers and details: what kind of damage was found."""
    import re

    text = message.split(": error: ", 1)[-1]
    text = text.split(": ", 1)[-1] if text.startswith("/") else text
    text = re.sub(r"\(.*?\)|0x[0-9a-f]+|\d+", "N", text)
    return text[:90]


def run_cases(clean: Path, work: Path, n_cases: int, seed: int, *,
              time_budget_s: float | None = None, ref: Reference | None = None) -> Outcome:
    """Try ``n_cases`` damaged copies of ``clean`` (or as many as fit the time budget).

    Parameters
    ----------
    clean : Path
        The clean bag directory.
    work : Path
        Scratch directory (emptied case by case).
    n_cases : int
    seed : int
        Seed of the case generator; case ``i`` uses ``random.Random(seed * 1_000_003 + i)``.
    time_budget_s : float, optional
        Stop starting new cases after this long.
    ref : Reference, optional
        The clean results, if already computed.
    """
    ref = ref or reference(clean, work)
    files = {suffix: next(p for p in sorted(clean.iterdir())
                          if p.name.endswith(suffix)) for suffix, _ in TARGETS}
    start = time.monotonic()
    result = Outcome()
    for i in range(n_cases):
        if time_budget_s is not None and time.monotonic() - start > time_budget_s:
            break
        rng = random.Random(seed * 1_000_003 + i)
        suffix = rng.choices([t for t, _ in TARGETS], [w for _, w in TARGETS])[0]
        kind = rng.choice(KINDS)
        target = files[suffix]
        bag = work / "case"
        shutil.rmtree(bag, ignore_errors=True)
        shutil.copytree(clean, bag)
        damaged, what = mutate(target.read_bytes(), kind, rng)
        (bag / target.name).write_bytes(damaged)
        case = f"case {i} (seed {seed}): {target.name}: {what}"
        result.cases += 1
        for command, argv in (("info", ["bag", "info", str(bag), "--json"]),
                              ("replay", ["replay", str(bag), "--offline", "--out",
                                          str(work / "out"), "--no-plot"])):
            shutil.rmtree(work / "out", ignore_errors=True)
            try:
                status, out, err = run_cli(argv)
            except Hang as exc:
                result.outcomes[command, "hang"] += 1
                result.violations.append(f"{case}: {command}: {exc}")
                continue
            if command == "info":
                try:
                    same = status == 0 and info_result(out) == ref.info
                except ValueError:
                    same = False
            else:
                same = status == 0 and errors_files(work / "out") == ref.errors_csv
            outcome = _judge("bag" if command == "info" else command, status, err, same)
            result.outcomes[command, outcome] += 1
            if outcome == "refused":
                result.messages[_kind_of(err.strip())] += 1
            elif outcome != "same":
                result.violations.append(f"{case}: {command}: {outcome}: exit {status}\n"
                                         f"{err[-3000:]}")
    return result


def make_clean_bag(path: Path, duration_s: float = 4.0, chunk_size: int = 1 << 15) -> Path:
    """A small compressed bag of the default scenario, several chunks (simbag)."""
    from rins_nav.live.simbag import write_scenario_bag
    from rins_sim.world.scenario import format_value, load_scenario
    from rins_testing import REPO_ROOT

    scenario = load_scenario(REPO_ROOT / "config" / "default.yaml",
                             [f"shared.duration_s={format_value(duration_s)}"])
    write_scenario_bag(path, scenario, compress=True, chunk_size=chunk_size)
    return path
