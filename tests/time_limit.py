"""A hard time limit for part of a test: a hang fails the test, with a sentence saying what hung, instead of
stalling the suite.  Never a speed assertion: the limits are far above what the work takes."""

from __future__ import annotations

import contextlib
import signal


class TimeLimitExceeded(Exception):
    """The block ran past its limit (raised from SIGALRM, so it interrupts Python code that loops)."""


@contextlib.contextmanager
def time_limit(seconds: int, what: str = "the block"):
    def expired(signum, frame):
        raise TimeLimitExceeded(f"{what} ran past {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(int(seconds))
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
