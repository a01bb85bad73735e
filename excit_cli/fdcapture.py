"""What native code writes to file descriptor 2, caught before it reaches the terminal.

C++ (urdfdom) and Rust (a Clarabel panic) write straight to the process's stderr, past
Python's ``sys.stderr``; redirecting the descriptor itself is the only way to catch that text.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass
class Captured:
    """The text written to descriptor 2 inside a :func:`stderr_captured` block.

    Attributes:
        text: filled in when the block ends (also when it raises); undecodable bytes replaced.
    """

    text: str = ""

    def lines(self) -> list[str]:
        return self.text.splitlines()


@contextmanager
def stderr_captured() -> Iterator[Captured]:
    """Redirect descriptor 2 into a temporary file for the block; restored even if it raises."""
    captured = Captured()
    if sys.stderr is not None:  # None when Python started with stderr closed
        sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # stderr closed (2>&-): nothing can leak, so nothing to capture
        saved = -1
    if saved < 0:  # outside the except: the block's own errors get no OSError as context
        yield captured
        return
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield captured
            finally:
                os.dup2(saved, 2)
                sink.seek(0)
                captured.text = sink.read().decode("utf-8", "replace")
    finally:
        os.close(saved)


@contextmanager
def stderr_kept_on_success() -> Iterator[None]:
    """Hold back what the block writes to descriptor 2, and write it out if the block succeeds.

    When the block raises, the caller's one-line message replaces that text (a Rust panic
    prints its message and a backtrace).
    """
    with stderr_captured() as captured:
        yield
    if captured.text and sys.stderr is not None:  # reached only on success: nothing hidden
        sys.stderr.write(captured.text)
