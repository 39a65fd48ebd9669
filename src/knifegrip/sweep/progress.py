"""The live progress bar of a sweep (rich): runs done, success rate so far, runs/s, time left."""

from __future__ import annotations

import time
from collections import Counter

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn


class SweepProgress:
    """Counts outcomes by status; draws a bar on stderr unless `quiet`.

    Runs per second and time left count only the runs of this invocation (not resumed ones).
    """

    def __init__(self, total: int, already_done: int = 0, *, quiet: bool = False) -> None:
        self.counts: Counter[str] = Counter()
        self._total, self._start_done = total, already_done
        self._t0 = time.perf_counter()
        self._bar: Progress | None = None
        if not quiet:
            self._bar = Progress(
                TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[line]}"), console=Console(stderr=True),
            )
            self._task = self._bar.add_task("sweep", total=total, completed=already_done, line=self.line())

    def line(self) -> str:
        """`success 83% (41/49 ok) · 0.38 runs/s · 9m12s left`."""
        done = sum(self.counts.values())
        ok = self.counts["ok"]
        elapsed = time.perf_counter() - self._t0
        rate = done / elapsed if done and elapsed > 0 else 0.0
        left = self._total - self._start_done - done
        eta = f"{int(left / rate // 60)}m{int(left / rate % 60):02d}s left" if rate > 0 else "-- left"
        success = f"success {100 * ok / done:.0f}% ({ok}/{done})" if done else "success --"
        errors = f" · {self.counts['error']} errors" if self.counts["error"] else ""
        return f"{success}{errors} · {rate:.2f} runs/s · {eta}"

    def advance(self, status: str) -> None:
        self.counts[status] += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, line=self.line())

    def __enter__(self) -> SweepProgress:
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()


__all__ = ["SweepProgress"]
