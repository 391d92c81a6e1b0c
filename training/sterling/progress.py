"""Progress of long jobs: a tqdm bar on a terminal; elsewhere (nohup, CI, a log file), where tqdm
draws nothing, a log line at most once a minute, so that a 10-minute hike or bag is not silent."""
import logging
import sys
import time

log = logging.getLogger("sterling.progress")


class LogProgress:
    """tqdm's interface as the commands use it (n, unit, update, refresh, set_postfix, close), logging
    `desc: n/total unit (p %)` at most every `period` s of wall time."""

    def __init__(self, total, desc, unit="it", period=60.0):
        self.total, self.desc, self.unit, self.period = total, desc, unit, period
        self.n, self.postfix = 0, ""
        self._t0 = self._last = time.monotonic()

    def update(self, k=1):
        self.n += k
        self.refresh()

    def set_postfix(self, **kw):
        self.postfix = ", ".join(f"{k} {v}" for k, v in kw.items())

    def refresh(self):
        now = time.monotonic()
        if now - self._last < self.period:
            return
        self._last = now
        share = f" ({100.0 * self.n / self.total:.0f} %)" if self.total else ""
        log.info("%s: %d/%d %s%s after %.0f s%s", self.desc, self.n, self.total, self.unit, share, now - self._t0,
                 f"; {self.postfix}" if self.postfix else "")

    def close(self):
        pass


def progress_bar(total, desc, unit="it", leave=True):
    """A tqdm bar on stderr when it is a terminal, else a LogProgress; None without tqdm on a terminal."""
    if not sys.stderr.isatty():
        return LogProgress(total, desc, unit)
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - python3-tqdm is installed by setup.sh
        return None
    return tqdm(total=total, desc=desc, unit=unit, dynamic_ncols=True, leave=leave, file=sys.stderr)
