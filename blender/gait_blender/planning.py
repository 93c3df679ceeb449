"""Planning off Blender's main thread.

Blender's data may only be touched on the main thread, so a request is split in three:
the main thread reads the scene (`extract.scene_meshes`), a `PlanJob` thread builds the
runtime's scene and plans (the runtime releases the GIL while it works), and the main
thread, polling from a modal operator's timer, writes the answer back. Cancelling sets
a flag the runtime's progress callback reads after each CMA-ES generation or policy
step, so a tour stops within one generation.
"""

from __future__ import annotations

import threading
import time


class Cancelled(Exception):
    """The user cancelled planning."""


class PlanJob:
    """Runs `work(progress)` on a daemon thread. `work` calls `progress(unit, done,
    total)` as the runtime reports; the job keeps the fraction done and answers False
    once `cancel()` was called, which stops the runtime's planning. `result` and `error`
    are set when `done`."""

    def __init__(self, work, name: str = "GAIT planning"):
        self._work = work
        self._cancel = threading.Event()
        self._done = threading.Event()
        self._lock = threading.Lock()
        self._fraction = 0.0
        self.result = None
        self.error: BaseException | None = None
        self.started_s = time.monotonic()
        self.seconds = 0.0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> "PlanJob":
        self.started_s = time.monotonic()
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            self.result = self._work(self.progress)
        except BaseException as e:  # noqa: BLE001 - handed to the main thread as a report
            self.error = Cancelled("planning was cancelled") if self._cancel.is_set() else e
        finally:
            self.seconds = time.monotonic() - self.started_s
            self._done.set()

    def progress(self, unit: str, done: int, total: int) -> bool:
        """The runtime's progress callback: records done / total, False to stop."""
        with self._lock:
            self._fraction = min(1.0, done / total) if total else 0.0
        return not self._cancel.is_set()

    @property
    def fraction(self) -> float:
        """Fraction of the planning done, 0..1."""
        with self._lock:
            return self._fraction

    @property
    def done(self) -> bool:
        return self._done.is_set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def cancel(self) -> None:
        """Asks the runtime to stop at its next progress report."""
        self._cancel.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Blocks until done (or `timeout` seconds); True when done."""
        return self._done.wait(timeout)
