"""One logging setup for every entry point (the command line, the API, each worker
process): a line per record on standard error, with the structured fields the code
passes (``action``, ``job``, ``worker``, ``attempt``, ...) written as ``key=value``."""

from __future__ import annotations

import logging
import sys

FIELDS = ("action", "job", "worker", "attempt", "outcome", "status", "cost", "why")
# libraries whose INFO lines say nothing to an operator (TOPP-RA's "Solver wrapper not
# supplied" at every timing, Alembic's migration context at every start): WARNING and up
QUIET = ("toppra", "alembic", "numba")


class FieldsFormatter(logging.Formatter):
    """``time level logger: message`` then the record's structured fields."""

    def __init__(self) -> None:
        super().__init__("%(asctime)s %(levelname)s %(name)s: %(message)s")

    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        fields = [f"{k}={getattr(record, k)}" for k in FIELDS if hasattr(record, k)]
        return f"{text} [{' '.join(fields)}]" if fields else text


def setup_logging(level: int = logging.INFO) -> None:
    """Send every logger's records at ``level`` and above to standard error, formatted
    by `FieldsFormatter`; calling it again replaces the handler, it does not add one."""
    root = logging.getLogger()
    for handler in list(root.handlers):
        if getattr(handler, "armsynth", False):
            root.removeHandler(handler)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(FieldsFormatter())
    handler.armsynth = True  # type: ignore[attr-defined]
    root.addHandler(handler)
    root.setLevel(level)
    for name in QUIET:
        logging.getLogger(name).setLevel(max(level, logging.WARNING))
