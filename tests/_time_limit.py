"""A per-call time limit for tests that run readers and commands on bad input (a hang fails)."""

import contextlib
import signal


class Hang(BaseException):
    """Raised by SIGALRM inside the limited block (a BaseException: a broad `except
    Exception` in the code under test cannot eat it)."""


@contextlib.contextmanager
def time_limit(seconds: int):
    def expire(signum, frame):
        raise Hang(f"still running after {seconds} s (a hang on bad input)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
