"""The progress line of a sweep on stderr."""

import math
import sys
import time

__all__ = ["AUTO_PROGRESS_AFTER_S"]

#: Seconds a sweep runs before ``progress=None`` starts showing progress.
AUTO_PROGRESS_AFTER_S = 2.0


def _format_duration(s):
    if s < 60:
        return f"{s:.1f} s" if s < 10 else f"{s:.0f} s"
    m, s = divmod(int(round(s)), 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class _StderrProgress:
    """One updating progress line on stderr (a new line per update when it is not a terminal)."""

    def __init__(self, total, auto):
        self.total = total
        self.auto = auto
        self.stream = sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.shown = False
        self.last = -math.inf
        self.width = 0

    def update(self, done, failed, elapsed, final=False):
        if self.auto and elapsed < AUTO_PROGRESS_AFTER_S and not self.shown:
            return
        now = time.perf_counter()
        if not final and now - self.last < (0.2 if self.tty else 5.0):
            return
        self.last = now
        text = f"sweep: {done}/{self.total} runs done"
        if failed:
            text += f" ({failed} failed)"
        text += f", {_format_duration(elapsed)} elapsed"
        if final:
            pass
        elif done:
            text += f", ~{_format_duration(elapsed / done * (self.total - done))} left"
        if self.tty:
            pad = max(self.width - len(text), 0)
            self.stream.write("\r" + text + " " * pad + ("\n" if final else ""))
            self.width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.shown = True

    def close(self, done, failed, elapsed):
        if self.shown:
            self.update(done, failed, elapsed, final=True)
