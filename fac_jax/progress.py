"""Progress on a terminal: a rich bar (frames done / total, frames/s, last evaluation's
success, time left) and one short line per evaluation; JSON lines instead when stdout is not
a terminal (logs, pipes) or when asked (`--json`). Nothing here loads JAX."""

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


def json_output(asked: bool = False) -> bool:
    """Whether lines go out as JSON: when asked (`--json`) or stdout is not a terminal."""
    return asked or not sys.stdout.isatty()


def json_line(row: dict) -> str:
    """A row as one JSON line, floats to 4 decimals."""
    return json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})


def duration(s: float) -> str:
    """Seconds for people: `46 s`, `12 min 05 s`, `2 h 03 min`."""
    s = round(s)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def _success(s) -> str:
    """One run's success, or a sweep program's (a list, one per run): mean, min, max."""
    if not isinstance(s, list):
        return f"success {s:.2f}"
    if len(s) == 1:
        return f"success {s[0]:.2f}"
    return f"success mean {sum(s) / len(s):.2f}, min {min(s):.2f}, max {max(s):.2f}"


def format_row(row: dict, fps: float, label: str = "") -> str:
    """One evaluation row as a line for people: `label | frames | success | return |
    frames/s | elapsed` (label, return and a zero rate left out when absent)."""
    parts = [label, f"{row['frames']:,} frames", _success(row["eval_success_rate"])]
    if "eval_return" in row:
        parts.append(f"return {row['eval_return']:.1f}")
    if fps > 0:  # 0: evaluated only, nothing trained
        parts.append(f"{fps:,.0f} frames/s")
    parts.append(f"{duration(row['wall_time_s'])} elapsed")
    return " | ".join(p for p in parts if p)


def format_summary(s: dict) -> str:
    """`fac train`'s last line (`runner.summary`'s dict, with rows) for people."""
    return (f"done: {s['frames']:,} frames in {duration(s['wall_time_s'])}; success final "
            f"{s['final_success']:.2f}, best {s['best_success']:.2f} at "
            f"{s['best_at_frames']:,} frames; files in {s['out']}: {', '.join(s['files'])}")


def format_sweep_plan(p: dict) -> str:
    """`fac sweep`'s first line (its plan's dict) for people."""
    devices = f"{p['devices']} device{'s' * (p['devices'] != 1)}"
    where = f"process {p['process']} of {p['processes']}, " if "process" in p else ""
    return (f"sweep {p['sweep']}: {p['runs']} runs, {p['missing']} to run in "
            f"{p['programs']} program{'s' * (p['programs'] != 1)} ({where}{devices})")


def format_sweep_done(d: dict) -> str:
    """`fac sweep`'s last line (`run_grid`'s dict) for people."""
    verb = "done:" if d["complete"] else "stopped after"
    parts = [f"{verb} {d['programs_run']} of {d['programs']} programs in "
             f"{duration(d['wall_time_s'])}"]
    parts += [f"{k} {d[k]}" for k in ("summary", "figure", "report") if d.get(k)]
    if not d["complete"]:
        parts.append("rerun the same command to resume")
    elif d.get("runs_missing"):
        parts.append(f"{d['runs_missing']} of the grid's runs not run yet")
    return "; ".join(parts)


class Progress:
    """`bar` (default: stdout is a terminal) shows a progress bar; `row(dict, fps)` prints
    the row as a JSON line (`json_lines`, default: stdout is not a terminal) or as
    `format_row`'s line after `label`, above the bar when there is one."""

    def __init__(self, total_frames: int, description: str, *, enabled: bool = True,
                 bar: bool | None = None, done_frames: int = 0,
                 json_lines: bool | None = None, label: str = ""):
        self.enabled, self.label = enabled, label
        self.json_lines = json_output() if json_lines is None else json_lines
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

    def row(self, row: dict, fps: float) -> None:
        if not self.enabled:
            return
        line = json_line(row) if self.json_lines else format_row(row, fps, self.label)
        if self._bar is not None:
            self._bar.console.print(line, markup=False, highlight=False)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
