"""Run the real ``msk`` command as a subprocess: with pipes, or with stderr on a
pseudo-terminal of a given width (as a user's terminal, or one that reports 0 columns)."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import select
import struct
import subprocess
import sys
import termios
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO

MSK = str(Path(sys.executable).with_name("msk"))
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def clean_env() -> dict[str, str]:
    """This environment without MSK_* settings or a COLUMNS/LINES override."""
    return {k: v for k, v in os.environ.items()
            if not k.startswith("MSK_") and k not in ("COLUMNS", "LINES")}


def msk(*argv: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    """``msk ARGV`` with stdout and stderr piped (not a terminal)."""
    return subprocess.run([MSK, *argv], capture_output=True, text=True, env=clean_env(),
                          timeout=timeout_s, stdin=subprocess.DEVNULL, check=False)


def open_terminal(columns: int, rows: int = 24) -> tuple[int, int]:
    """(master, slave) of a new pseudo-terminal that reports ``columns`` x ``rows``."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    return master, slave


def read_all(master: int, proc: subprocess.Popen[str] | None = None,
             timeout_s: float = 120.0) -> str:
    """Everything written to the terminal until its last writer closes it."""
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.5)
        if not ready:
            if proc is not None and proc.poll() is not None:
                break
            continue
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: the slave side is closed
            break
        if not data:
            break
        chunks.append(data)
    return b"".join(chunks).decode("utf-8", errors="replace")


def msk_on_terminal(argv: Sequence[str], columns: int,
                    timeout_s: float = 300.0) -> tuple[int, str, str]:
    """(exit status, stdout, what the terminal on stderr received) of ``msk ARGV``."""
    master, slave = open_terminal(columns)
    try:
        with subprocess.Popen([MSK, *argv], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=slave, env=clean_env(), text=True) as proc:
            os.close(slave)
            slave = -1
            screen = read_all(master, proc, timeout_s)
            out = proc.stdout.read() if proc.stdout else ""
            code = proc.wait(timeout=30)
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    return code, out, screen


def displayed_lines(screen: str) -> list[str]:
    """What a terminal shows line by line, each redraw (after a carriage return) apart,
    without escape sequences."""
    return [s for s in re.split(r"[\r\n]", ANSI.sub("", screen)) if s]


def text_stream(fd: int) -> IO[str]:
    """A line-buffered text stream on the file descriptor ``fd`` (closed with it)."""
    return open(fd, "w", buffering=1, encoding="utf-8", closefd=True)
