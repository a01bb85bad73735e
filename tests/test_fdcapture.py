"""Text written to file descriptor 2 by native code, caught or passed on."""

from __future__ import annotations

import os

import pytest

from excit_cli.fdcapture import stderr_captured, stderr_kept_on_success


def test_what_is_written_to_descriptor_2_is_captured_not_shown(capfd):
    """Bytes written past sys.stderr land in the capture, none on the terminal."""
    with stderr_captured() as captured:
        os.write(2, b"Error: no inertial\nsecond line\n")
    assert captured.lines() == ["Error: no inertial", "second line"]
    assert capfd.readouterr().err == ""


def test_the_capture_is_filled_even_when_the_block_raises(capfd):
    """The descriptor is restored and the text kept when the body raises."""
    with pytest.raises(RuntimeError), stderr_captured() as captured:
        os.write(2, b"panicked\n")
        raise RuntimeError("boom")
    assert captured.text == "panicked\n"
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"


def test_held_text_is_written_out_after_a_success_only(capfd):
    """A successful block's text reaches stderr afterwards; a failing block's does not."""
    with stderr_kept_on_success():
        os.write(2, b"solver note\n")
    assert capfd.readouterr().err == "solver note\n"
    with pytest.raises(ValueError), stderr_kept_on_success():
        os.write(2, b"thread panicked at ...\n")
        raise ValueError("panic")
    assert capfd.readouterr().err == ""


def test_with_stderr_closed_the_blocks_own_error_carries_no_os_error_as_context():
    """2>&-: the capture steps aside, and an error of the block is not chained to EBADF."""
    saved = os.dup(2)
    os.close(2)
    try:
        with pytest.raises(ValueError) as error, stderr_captured():
            raise ValueError("the block's own")
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    assert error.value.__context__ is None
