"""Where the `marcopolo` binary is, and running one of its commands.

The package talks to the service over gRPC and needs no binary for that;
`World.from_scenario` (the `snapshot` command) and `local_server()` (the
`serve` command) do. The binary is, in this order:

1. `$MARCOPOLO_BIN`, when that is set (an error if it names no executable);
2. the one the installed wheel carries, `marcopolo/_bin/marcopolo`;
3. `marcopolo` on PATH.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from .errors import BinaryError

#: Where a wheel carries the binary.
BUNDLED = Path(__file__).resolve().parent / "_bin" / "marcopolo"


def bundled_binary() -> Path | None:
    """The binary this install carries, or None (a build without it)."""
    if BUNDLED.is_file() and os.access(BUNDLED, os.X_OK):
        return BUNDLED
    return None


def why_not_bundled() -> str:
    """Why this install carries no binary, as its build recorded it."""
    try:
        from . import _build
    except ImportError:
        return "this copy of the package was not installed by pip"
    if _build.CARRIES_BINARY:
        return "the bundled marcopolo/_bin/marcopolo is missing or not executable"
    return str(_build.WHY_NOT)


def find_binary() -> Path:
    """The marcopolo binary: `$MARCOPOLO_BIN`, else the bundled one, else
    `marcopolo` on PATH.

    Raises:
        BinaryError: MARCOPOLO_BIN names no executable file, or it is unset,
            the install carries no binary and there is no `marcopolo` on PATH
            (the message says what to do).
    """
    named = os.environ.get("MARCOPOLO_BIN")
    if named:
        path = Path(named)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise BinaryError(f"MARCOPOLO_BIN={named} is not an executable file")
        return path
    bundled = bundled_binary()
    if bundled is not None:
        return bundled
    found = shutil.which("marcopolo")
    if found is None:
        raise BinaryError(
            "no marcopolo binary: this install carries none "
            f"({why_not_bundled()}), MARCOPOLO_BIN is not set and it is not on PATH. "
            "Install a wheel that carries it (pip install marcopolo-tracking, or from a "
            "checkout with cargo: pip install ./clients/python), install the binary "
            "(cargo install --locked --path . in a checkout), or set MARCOPOLO_BIN "
            "to its path (target/release/marcopolo)"
        )
    return Path(found)


def run_binary(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    """Runs `marcopolo ARGS...` and returns it when it exits with status 0.

    Raises:
        BinaryError: the binary is missing, could not be started, ran past
            `timeout` seconds, or exited with another status (its stderr is
            in the message).
    """
    binary = find_binary()
    command = " ".join([str(binary), *args])
    try:
        done = subprocess.run([str(binary), *args], capture_output=True, text=True, timeout=timeout)
    except OSError as e:
        raise BinaryError(f"`{command}` could not start: {e}") from e
    except subprocess.TimeoutExpired as e:
        raise BinaryError(f"`{command}` ran for more than {timeout} s") from e
    if done.returncode != 0:
        raise BinaryError(f"`{command}` failed with exit status {done.returncode}: {done.stderr.strip()}")
    return done
