"""Ending the processes a test started: by their PIDs only, politely first."""
import signal
import subprocess
from typing import Iterable


def stop_all(procs: Iterable[subprocess.Popen], sig: int = signal.SIGINT,
             timeout: float = 30.0) -> None:
    """Send ``sig`` to every one still running, wait up to ``timeout`` s each, then SIGKILL."""
    procs = list(procs)
    for p in procs:
        if p.poll() is None:
            p.send_signal(sig)
    for p in procs:
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def interrupt_when(argv, ready, timeout: float = 120.0, stop_timeout: float = 120.0):
    """Start ``argv``, wait until ``ready(proc)`` holds (polled, a condition with a timeout),
    send SIGINT (a terminal's Ctrl-C) to that PID; returns ``(status, stdout, stderr)``."""
    import time
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and proc.poll() is None and not ready(proc):
            time.sleep(0.02)                        # polling a condition, not a result
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=stop_timeout)
    finally:
        stop_all([proc], signal.SIGKILL, 10.0)
    return proc.returncode, out, err


def interrupt_on_lines(argv, lines, timeout: float = 120.0, stop_timeout: float = 120.0):
    """Start ``argv`` with its standard error in a file; each time the next text of ``lines``
    appears there, send SIGINT (a terminal's Ctrl-C); returns ``(status, stdout, stderr)``."""
    import tempfile
    import time
    with tempfile.TemporaryFile("w+") as err_file, tempfile.TemporaryFile("w+") as out_file:
        proc = subprocess.Popen(argv, stdout=out_file, stderr=err_file, text=True)
        try:
            deadline = time.monotonic() + timeout
            for text in lines:
                while True:
                    err_file.seek(0)
                    if text in err_file.read():
                        break
                    assert proc.poll() is None, f"ended before {text!r}: {_read(err_file)}"
                    assert time.monotonic() < deadline, f"no {text!r} in {timeout} s"
                    time.sleep(0.02)                # polling a condition, not a result
                proc.send_signal(signal.SIGINT)
            proc.wait(timeout=stop_timeout)
        finally:
            stop_all([proc], signal.SIGKILL, 10.0)
        return proc.returncode, _read(out_file), _read(err_file)


def _read(f) -> str:
    f.seek(0)
    return f.read()


def interrupt_at_terminal(argv, pattern: str, timeout: float = 120.0,
                          stop_timeout: float = 120.0):
    """Start ``argv`` with its standard error on a pseudo-terminal, as a user's shell gives it
    (so its progress bar draws), send SIGINT once the terminal shows ``pattern`` (a regular
    expression); returns ``(status, stdout, stderr)``, the terminal's text as stderr."""
    import os
    import pty
    import re
    import select
    import tempfile
    import time
    import fcntl
    import struct
    import termios
    master, slave = pty.openpty()
    # a terminal's size (80 x 24): a new pseudo-terminal has 0 columns, and a progress bar
    # cut to 0 columns draws nothing
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    shown = []
    with tempfile.TemporaryFile("w+") as out_file:
        proc = subprocess.Popen(argv, stdout=out_file, stderr=slave, stdin=subprocess.DEVNULL)
        os.close(slave)

        def drain(wait: float) -> bool:
            """Read what the terminal shows; False once it is closed."""
            if not select.select([master], [], [], wait)[0]:
                return True
            try:
                chunk = os.read(master, 65536)
            except OSError:                          # EIO: every writer closed it
                return False
            shown.append(chunk.decode(errors="replace"))
            return bool(chunk)
        try:
            deadline = time.monotonic() + timeout
            while not re.search(pattern, "".join(shown)):
                assert proc.poll() is None, f"ended before {pattern!r}: {''.join(shown)}"
                assert time.monotonic() < deadline, f"no {pattern!r} in {timeout} s"
                drain(0.05)                          # waiting on a condition, not a result
            proc.send_signal(signal.SIGINT)
            deadline = time.monotonic() + stop_timeout
            while drain(0.05) and time.monotonic() < deadline:
                if proc.poll() is not None and not select.select([master], [], [], 0)[0]:
                    break
            proc.wait(timeout=max(1.0, deadline - time.monotonic()))
        finally:
            stop_all([proc], signal.SIGKILL, 10.0)
            os.close(master)
        return proc.returncode, _read(out_file), "".join(shown)
