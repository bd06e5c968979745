"""Progress on a terminal: a rich bar (frames done / total, frames/s, last evaluation's
success, time left); JSON lines stay on stdout for logs and pipes."""

from __future__ import annotations

import json
import sys


def sub_chunk(chunk: int, max_pieces: int = 20) -> int:
    """The smallest divisor of `chunk` that splits it into at most `max_pieces` equal pieces
    (one compiled program of that many iterations serves every piece)."""
    for d in range(1, chunk + 1):
        if chunk % d == 0 and chunk // d <= max_pieces:
            return d
    return chunk


class Progress:
    """`bar` (default: stdout is a terminal) shows a progress bar; `row(dict)` prints a JSON
    line either way (above the bar when there is one)."""

    def __init__(self, total_frames: int, description: str, *, enabled: bool = True,
                 bar: bool | None = None, done_frames: int = 0):
        self.enabled = enabled
        self._bar = None
        if enabled and (sys.stdout.isatty() if bar is None else bar):
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress,
                                       TextColumn, TimeRemainingColumn)

            self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(),
                                     MofNCompleteColumn(), TextColumn("frames"),
                                     TextColumn("{task.fields[fps]:>7.0f} frames/s"),
                                     TextColumn("success {task.fields[success]}"),
                                     TimeRemainingColumn())
            self._bar.start()
            self._task = self._bar.add_task(description, total=total_frames,
                                            completed=done_frames, fps=0.0, success="-")

    def update(self, frames: int, fps: float, success: float | None = None) -> None:
        if self._bar is not None:
            extra = {} if success is None else {"success": f"{success:.2f}"}
            self._bar.update(self._task, completed=frames, fps=fps, **extra)

    def row(self, row: dict) -> None:
        if not self.enabled:
            return
        line = json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})
        if self._bar is not None:
            self._bar.console.print(line, markup=False, highlight=False)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
