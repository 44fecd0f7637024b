"""Limits every solve shares, importable without CasADi (the command line's --help reads them)."""

SAFETY_WALL_TIME_S = 900.0
"""The default wall-clock limit of a solve: a safety net far above any solve's time on a loaded
2-core machine, so that the iteration limit and the tolerances decide a result, not the clock
(an overrun is reported as a failure: optimize.codesign.WALL_TIME_STATUSES)."""
