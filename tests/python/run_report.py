"""Lines that tests want in the run's summary (events, wall times, errors against references).

Tests append here; conftest.py prints them at the end of every pytest run, so the numbers are
in the CI log without `pytest -s`.
"""
LINES: list[str] = []
