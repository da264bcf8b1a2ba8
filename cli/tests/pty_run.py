"""Runs a command on a pseudo-terminal, as a person at a terminal runs it, for
cli/tests/terminal.rs.

usage: pty_run.py TIMEOUT_S INTERRUPT_AFTER_S COMMAND [ARG...]

The command's stdin, stdout and stderr are the terminal. INTERRUPT_AFTER_S > 0 types Ctrl-C
then. Prints everything the command wrote, then `exit N` (its exit code) or `TIMEOUT` (it was
still running after TIMEOUT_S and was killed: a hang)."""
import os
import pty
import select
import signal
import sys
import time

timeout, interrupt_after, argv = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3:]
pid, fd = pty.fork()
if pid == 0:
    os.execv(argv[0], argv)
start = time.monotonic()
out = b""
interrupted = False
while True:
    now = time.monotonic() - start
    if interrupt_after > 0 and not interrupted and now >= interrupt_after:
        os.write(fd, b"\x03")
        interrupted = True
    if now > timeout:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        sys.stdout.write(out.decode(errors="replace") + "\nTIMEOUT\n")
        sys.exit(0)
    ready, _, _ = select.select([fd], [], [], 0.05)
    if ready:
        try:
            data = os.read(fd, 65536)
        except OSError:  # the terminal closed: the command ended
            data = b""
        if not data:
            break
        out += data
_, status = os.waitpid(pid, 0)
sys.stdout.write(out.decode(errors="replace") + f"\nexit {os.waitstatus_to_exitcode(status)}\n")
