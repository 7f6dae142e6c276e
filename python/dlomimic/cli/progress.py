"""The command line's progress bars (tqdm, on stderr): adapters of the reports the library makes
as it goes (`run_trials`' and the runners' `on_trial`, a session's `SessionHook`, `render_clip`'s
`progress`, the main job's `JobHook`). The library itself draws nothing."""
from __future__ import annotations

from ..main_job import JobHook
from ..execution.hooks import SessionHook

__all__ = ["TrialBar", "SessionBar", "FrameBar", "JobBars"]


class TrialBar:
    """A bar of trials (or probes) for `on_trial(done, total, record)`: made at the first report,
    advanced by each finished trial, set to a round's count by a report without a record (a
    tolerance study's rounds, whose total shrinks as bisections end). A context manager closes it."""

    def __init__(self, description: str, unit: str = "trial", enabled: bool = True):
        self.description, self.unit, self.enabled, self.bar = description, unit, enabled, None

    def __call__(self, done: int, total: int, record=None) -> None:
        from tqdm import tqdm

        if self.bar is None:
            self.bar = tqdm(total=total, initial=done, disable=not self.enabled, desc=self.description,
                            unit=self.unit, dynamic_ncols=True, smoothing=0.1)
            return
        self.bar.total = total
        if record is None:
            self.bar.n = done
            self.bar.refresh()
        else:
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> "TrialBar":
        return self

    def __exit__(self, *_) -> None:
        self.close()


class SessionBar(SessionHook):
    """A bar over the plan's demonstration time of a `run_plan` session."""

    def __init__(self, label: str = "run_plan"):
        self.label, self.bar = label, None

    def chunk_done(self, demo_time_s: float, demo_duration_s: float) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=round(demo_duration_s, 1), unit="s", desc=self.label, leave=False,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s(demo) [{elapsed}]")
        self.bar.n = round(min(demo_time_s, demo_duration_s), 1)
        self.bar.refresh()

    def session_ended(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class FrameBar:
    """A bar of rendered frames for `render_clip(progress=...)`; a context manager closes it."""

    def __init__(self):
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="frame", desc="render", leave=False)
        self.bar.update(done - self.bar.n)

    def __enter__(self) -> "FrameBar":
        return self

    def __exit__(self, *_) -> None:
        if self.bar is not None:
            self.bar.close()


class JobBars(JobHook):
    """The main job's bars: the demonstration's recorded time, the executions per condition and,
    for executions in this process, each one's session."""

    def __init__(self):
        self.recording_bar = self.executions_bar = None

    def recording(self, t_s: float) -> None:
        from tqdm import tqdm

        if self.recording_bar is None:
            self.recording_bar = tqdm(total=None, unit="s", desc="record demonstration",
                                      bar_format="{desc}: {n:.1f} s recorded [{elapsed}]")
        self.recording_bar.n = round(t_s, 1)
        self.recording_bar.refresh()

    def recorded(self) -> None:
        if self.recording_bar is not None:
            self.recording_bar.close()

    def executions(self, done: int, total: int, workers: int) -> None:
        from tqdm import tqdm

        if self.executions_bar is None:
            label = "conditions" if workers == 1 else f"conditions ({workers} processes)"
            self.executions_bar = tqdm(total=total, desc=label)
        self.executions_bar.update(done - self.executions_bar.n)
        if done == total:
            self.executions_bar.close()

    def session_hooks(self, condition: str) -> list:
        return [SessionBar(f"execute {condition}")]

    def close(self) -> None:
        for bar in (self.recording_bar, self.executions_bar):
            if bar is not None:
                bar.close()
