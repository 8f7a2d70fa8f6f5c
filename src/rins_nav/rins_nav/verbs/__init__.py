"""The command layer: one module per ``rins`` verb, turning options into library calls.

:mod:`rins_nav.cli` holds the verb table; each verb module exposes ``add_arguments(parser)``
and ``run(args) -> int``. A verb checks its options and paths, calls the libraries
(:mod:`rins_nav.core`, :mod:`rins_nav.bag`, :mod:`rins_nav.report`, :mod:`rins_nav.campaign`,
:mod:`rins_nav.live`) and prints their results; no library imports a module of this package.
A new verb is a module here and a row of :data:`rins_nav.cli.VERBS`.
"""
