"""SIGTERM and Ctrl-C stop a command cleanly wherever they land (rins_nav.interrupt)."""

from __future__ import annotations

import gc
import signal
import sys

import pytest

from rins_nav import interrupt


def test_a_signal_in_plain_code_raises_at_once_and_the_handlers_come_back():
    before = signal.getsignal(signal.SIGTERM)
    with interrupt.stop_on_signals():
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGTERM)
        assert interrupt.requested()
    assert signal.getsignal(signal.SIGTERM) is before
    interrupt.check()  # outside a command's handlers a request left over does nothing
    with interrupt.stop_on_signals():  # a new command forgets the old request
        assert not interrupt.requested()
        interrupt.check()


def test_a_signal_inside_a_gc_callback_is_not_lost(monkeypatch):
    """Raised inside a gc callback the interrupt would be printed and dropped; it is kept
    for the next check instead, and nothing is printed."""
    unraisable = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    fired = []

    def callback(phase, info):
        if phase == "start" and not fired:
            fired.append(phase)
            signal.raise_signal(signal.SIGTERM)

    gc.callbacks.append(callback)
    try:
        with interrupt.stop_on_signals():
            gc.collect()
            assert fired and interrupt.requested()
            with pytest.raises(KeyboardInterrupt):
                interrupt.check()
    finally:
        gc.callbacks.remove(callback)
    assert unraisable == []


def test_a_signal_inside_execd_source_waits_for_the_check():
    """Out of exec'd source CPython would end the process by SIGINT at exit even after the
    command handled the interrupt; it is raised by the next check, outside."""
    with interrupt.stop_on_signals():
        ns: dict = {}
        exec("import signal\nsignal.raise_signal(signal.SIGTERM)\ndone = True\n", ns)
        assert ns["done"] and interrupt.requested()
        with pytest.raises(KeyboardInterrupt):
            interrupt.check()


def test_an_ignored_sigint_stays_ignored_and_a_default_one_is_replaced():
    """(The suite itself may run with SIGINT ignored, as a background job: both set here.)"""
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.stop_on_signals():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
        signal.signal(signal.SIGINT, signal.default_int_handler)
        with interrupt.stop_on_signals():
            assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)
