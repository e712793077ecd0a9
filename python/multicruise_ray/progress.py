"""The driver's live count: a one-line bar on a terminal, else one line per finished run."""

import sys
import time


class Progress:
    def __init__(self, total, stream=None):
        self.total = total
        self.done = 0
        self.failed = 0
        self.errors = 0
        self.running = 0
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.started = time.monotonic()

    def _line(self):
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        elapsed = time.monotonic() - self.started
        return (
            f"ray-suite [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs, "
            f"{self.running} queued or running, {self.failed} failed, {self.errors} not run ({elapsed:.0f} s)"
        )

    def update(self, running):
        self.running = running
        if self.tty:
            self.stream.write("\r" + self._line())
            self.stream.flush()

    def finished(self, run_id, status, detail=""):
        self.done += 1
        if status == "failed":
            self.failed += 1
        elif status == "error":
            self.errors += 1
        line = f"[{self.done}/{self.total}] {run_id}: {status}{' — ' + detail if detail else ''}"
        if self.tty:
            if status != "ok":
                self.stream.write("\r\033[K" + line + "\n")
            self.stream.write("\r" + self._line())
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
