"""Warp's runtime started without its "CUDA driver not found" line on a machine with no GPU.

Warp prints ``Warp CUDA warning: Could not find or load the NVIDIA CUDA driver. GPU execution
will not be available.`` from its native library (C ``stderr``) when it starts on a machine
without an NVIDIA driver: harmless for a CPU run, and printed on every run, ``--quiet`` or not.
``init()`` starts Warp with file descriptor 2 sent to a temporary file, then writes back
everything Warp printed there except that line, and records whether the driver was missing
(``CUDA_DRIVER_MISSING``) so that asking for ``--device cuda`` can say why there is none.
"""

from __future__ import annotations

import os
import sys
import tempfile

DRIVER_LINE = "Could not find or load the NVIDIA CUDA driver"
CUDA_DRIVER_MISSING = False
_started = False


def init() -> None:
    """``wp.init()`` with the driver-missing line kept off the terminal (once per process)."""
    global CUDA_DRIVER_MISSING, _started
    if _started:
        return
    import warp as wp

    _started = True
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no real stderr (an embedding host): start as Warp does
        wp.init()
        return
    with tempfile.TemporaryFile(mode="w+b") as capture:
        os.dup2(capture.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            text = capture.read().decode("utf-8", "replace")
    kept = []
    for line in text.splitlines(keepends=True):
        if DRIVER_LINE in line:
            CUDA_DRIVER_MISSING = True
        else:
            kept.append(line)
    if kept:
        sys.stderr.write("".join(kept))
        sys.stderr.flush()
