"""A dependency-free progress bar on stderr for long CLI work (bench, batch, demo)."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


class Progress:
    """``with Progress(total, "bench") as p: ... p.update(label="sphere 512")``.

    Draws ``label [#####.....] 12/40 0:07 <1:02`` on one line when stderr is a terminal,
    and one plain line per 10 % otherwise (logs, CI). ``enabled=False`` is silent.

    A stream that cannot be written (stderr closed, a full device, a pipe whose reader
    left) silences the bar for good instead of stopping the work it reports on.
    """

    def __init__(self, total: int, title: str = "", enabled: bool = True, stream=None):
        self.total = max(int(total), 1)
        self.title = title
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        try:
            self.tty = bool(enabled and self.stream.isatty())
        except (AttributeError, OSError, ValueError):  # None, closed or not a stream
            self.tty = False
        self.done = 0
        self.start = time.perf_counter()
        self._last_decile = -1

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, n: int = 1, label: str = "") -> None:
        self.done = min(self.done + n, self.total)
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        if self.tty:
            width = 24
            fill = int(width * self.done / self.total)
            bar = "#" * fill + "." * (width - fill)
            line = (
                f"\r{self.title} [{bar}] {self.done}/{self.total} "
                f"{_clock(elapsed)} <{_clock(eta)} {label}"
            )
            self._write(line[:160].ljust(100))
        else:
            decile = 10 * self.done // self.total
            if decile != self._last_decile:
                self._last_decile = decile
                self._write(
                    f"{self.title}: {self.done}/{self.total} ({_clock(elapsed)} elapsed) {label}\n"
                )

    def close(self) -> None:
        if self.tty and self.enabled:
            self._write("\n")

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (AttributeError, OSError, ValueError):  # None, full, closed: stay quiet
            self.enabled = False


def track(items: Iterable[T], total: int, title: str = "", enabled: bool = True) -> Iterator[T]:
    """Iterate with a :class:`Progress` bar."""
    with Progress(total, title, enabled) as p:
        for item in items:
            yield item
            p.update()


def _clock(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 60}:{s % 60:02d}"
