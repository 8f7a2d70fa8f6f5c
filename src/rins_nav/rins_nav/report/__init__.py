"""The report library: the paper's cases and beyond as runs, figures, effect tables, html.

:func:`rins_nav.report.make.make_report` writes the whole report; the ``rins report``
command (:mod:`rins_nav.verbs.report`) turns its options into that call.
"""
