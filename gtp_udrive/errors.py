"""How the command line reports an error: one line for bad input, not a traceback.

:func:`run_cli` runs a command's ``main(argv)``: bad input (:data:`USER_ERRORS`)
becomes ``<command>: error: <message>`` on stderr and exit status 2, Ctrl-C
``<command>: interrupted`` and exit status 130. ``GTP_UDRIVE_TRACEBACK=1``
(:data:`TRACEBACK_ENV`) re-raises instead, with the full traceback.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence

TRACEBACK_ENV = "GTP_UDRIVE_TRACEBACK"
"""Set to ``1`` to re-raise errors with their traceback instead of the one-line message."""
USER_ERRORS = (
    ValueError,
    FileNotFoundError,
    FileExistsError,
    NotADirectoryError,
    IsADirectoryError,
)
"""Errors of bad input (ConfigError is a ValueError): one line, no traceback."""


def _message(err: BaseException) -> str:
    """The error's text; an OSError as ``<reason>: <file>`` without ``[Errno N]``."""
    if isinstance(err, OSError) and err.strerror and err.filename is not None:
        return f"{err.strerror}: {err.filename}"
    return str(err)


def run_cli(name: str, fn: Callable[[list[str]], int | None], argv: Sequence[str]) -> int:
    """Run ``fn(argv)`` as the command ``name``; its exit status.

    A user-input error (:data:`USER_ERRORS`) prints ``<name>: error: <message>`` and a
    hint on stderr and gives 2; Ctrl-C prints ``<name>: interrupted`` and gives 130.
    With ``GTP_UDRIVE_TRACEBACK=1`` both are re-raised (full traceback).
    """
    debug = os.environ.get(TRACEBACK_ENV) == "1"
    try:
        return int(fn(list(argv)) or 0)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except USER_ERRORS as err:
        if debug:
            raise
        print(f"{name}: error: {_message(err)}", file=sys.stderr)
        print(f"{name}: (set {TRACEBACK_ENV}=1 to see the traceback)", file=sys.stderr)
        return 2
