"""Progress of long steps: a tqdm bar on a terminal, log lines elsewhere.

Library code reports through the ``logging`` logger ``glider_casadi`` (the package installs a
``NullHandler``, so nothing shows unless the application configures logging; the command line
shows INFO and above on stderr as ``glider-casadi: ...``). :func:`progress` gives a tqdm bar
when stderr is a terminal, and otherwise (log files, CI, pipes) one INFO line per 10 % of the
work or per 10 s, never carriage returns.
"""

from __future__ import annotations

import logging
import sys
import time
from typing import Any

log = logging.getLogger("glider_casadi")

LINE_FRACTION = 0.1  # a line per 10 % of the work ...
LINE_SECONDS = 10.0  # ... or per 10 s, whichever comes first


class LineProgress:
    """The tqdm calls the package uses (``update``, ``close``) as log lines."""

    def __init__(self, total: int, desc: str, unit: str, initial: int = 0) -> None:
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.started = self.last_time = time.monotonic()
        self.last_n = initial
        log.info("%s: %d/%d %s to do", desc, total - initial, total, unit)

    def update(self, n: int = 1) -> None:
        """Count ``n`` more units done; log a line when 10 % more or 10 s have passed."""
        self.n += n
        now = time.monotonic()
        if self.n - self.last_n >= LINE_FRACTION * self.total or now - self.last_time >= LINE_SECONDS:
            self._line(now)

    def _line(self, now: float) -> None:
        percent = 100.0 * self.n / self.total if self.total else 100.0
        log.info(
            "%s: %d/%d %s (%.0f %%, %.1f s)", self.desc, self.n, self.total, self.unit, percent, now - self.started
        )
        self.last_n, self.last_time = self.n, now

    def close(self) -> None:
        """Log the final count (if not just logged)."""
        if self.n != self.last_n:
            self._line(time.monotonic())


def progress(total: int, desc: str, unit: str = "it", initial: int = 0) -> Any:
    """A progress reporter with ``update(n)`` and ``close()``: tqdm when stderr is a terminal,
    else :class:`LineProgress` (INFO lines on the ``glider_casadi`` logger)."""
    try:
        terminal = sys.stderr.isatty()
    except (AttributeError, ValueError):
        terminal = False
    if terminal:
        from tqdm.auto import tqdm

        return tqdm(total=total, initial=initial, unit=unit, desc=desc, leave=False)
    return LineProgress(total, desc, unit, initial)
