"""The run's log: everything a run prints, also in ``RUN.log`` beside its run file.

``RunLog`` copies what is written to ``sys.stdout`` and ``sys.stderr`` while it is installed
(``with RunLog() as log``): into memory until the run knows its output (``open(run_file)``,
called by ``runner.run`` once the run file is checked and locked, so a refused run leaves no
log), then into ``RUN.log`` (appended to: a restart's log follows the run's; each command
starts with a header line naming it, the time and the versions). The progress line's
terminal redraws (``\\r``) go in as one line every ``PROGRESS_SECONDS``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

PROGRESS_SECONDS = 10.0


def log_path(run_file) -> Path:
    """``RUN.log`` beside run file ``RUN.h5``."""
    run_file = Path(run_file)
    return run_file.with_name(f"{run_file.stem}.log")


class _Tee:
    """A text stream that writes to ``stream`` and to ``log``."""

    def __init__(self, stream, log: RunLog):
        self._stream, self._log = stream, log

    def write(self, text: str) -> int:
        self._log.add(text)
        return self._stream.write(text)

    def flush(self) -> None:
        self._stream.flush()
        self._log.flush()

    def __getattr__(self, name):  # isatty, fileno, encoding, ...: the terminal's
        return getattr(self._stream, name)


class RunLog:
    """Tee of stdout and stderr into a run's log file (see the module docstring)."""

    def __init__(self, command: str | None = None):
        if command is None:
            command = " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])
        self.command = command
        self.pending: list = []
        self.file = None
        self.path = None
        self.last_progress = -float("inf")
        self.saved = None

    def __enter__(self) -> RunLog:
        self.saved = (sys.stdout, sys.stderr)
        sys.stdout, sys.stderr = _Tee(sys.stdout, self), _Tee(sys.stderr, self)
        return self

    def __exit__(self, *exc) -> None:
        if self.saved is not None:
            sys.stdout, sys.stderr = self.saved
            self.saved = None
        self.close()

    def add(self, text: str) -> None:
        if "\r" in text:  # a progress redraw: one line now and then
            line = text.rsplit("\r", 1)[-1].strip()
            now = time.monotonic()
            if not line or now - self.last_progress < PROGRESS_SECONDS:
                return
            self.last_progress = now
            text = line + "\n"
        if self.file is None:
            self.pending.append(text)
        else:
            try:
                self.file.write(text)
            except (OSError, ValueError):  # a full disk: the log is not worth the run
                self.file = None

    def open(self, run_file) -> Path:
        """Start writing ``RUN.log`` beside ``run_file`` (appending), with what was printed so
        far."""
        import warp as wp

        from ._version import __version__

        self.path = log_path(run_file)
        try:
            self.file = open(self.path, "a", encoding="utf-8", buffering=1)  # noqa: SIM115
        except OSError:
            self.file = None
            return self.path
        stamp = time.strftime("%Y-%m-%d %H:%M:%S %Z")
        self.file.write(
            f"== {stamp}: {self.command} (warpsph {__version__}, warp {wp.config.version})\n"
        )
        for text in self.pending:
            self.file.write(text)
        self.pending = []
        return self.path

    def flush(self) -> None:
        if self.file is not None:
            try:
                self.file.flush()
            except (OSError, ValueError):
                self.file = None

    def close(self) -> None:
        if self.file is not None:
            try:
                self.file.close()
            except OSError:
                pass
            self.file = None


__all__ = ["RunLog", "log_path"]
