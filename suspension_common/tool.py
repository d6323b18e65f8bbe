"""What every command-line tool shares: one-line errors and a quiet Ctrl-C."""
from __future__ import annotations

import functools
import sys
from typing import Callable

from .errors import SuspensionError

#: Exit status of a program stopped by Ctrl-C: 128 + SIGINT.
EXIT_INTERRUPTED = 130
#: Exit status of bad input (the same as argparse's for a bad command line).
EXIT_BAD_INPUT = 2


def report_error(prog: str, exc: BaseException) -> int:
    """Print ``prog: error: <the message on one line>``; returns the bad-input exit status."""
    print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return EXIT_BAD_INPUT


def tool_main(prog: str) -> Callable[[Callable[..., int]], Callable[..., int]]:
    """Decorate a tool's ``main`` so that errors end it with one line and an exit status.

    A :class:`SuspensionError` prints ``prog: error: <one line>`` and exits 2; Ctrl-C prints
    ``prog: interrupted`` and exits 130, no traceback.
    """
    def decorate(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def wrapper(*args, **kwargs) -> int:
            try:
                return main(*args, **kwargs)
            except SuspensionError as exc:
                return report_error(prog, exc)
            except KeyboardInterrupt:
                print(f"\n{prog}: interrupted", file=sys.stderr)
                return EXIT_INTERRUPTED
        return wrapper
    return decorate
