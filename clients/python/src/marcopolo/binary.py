"""Where the `marcopolo` binary is, and running one of its commands.

The package talks to the service over gRPC and needs no binary for that;
only `World.from_scenario` (the `snapshot` command) does. The binary is
`$MARCOPOLO_BIN` when that is set, else `marcopolo` on PATH."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from .errors import BinaryError


def find_binary() -> Path:
    """The marcopolo binary: `$MARCOPOLO_BIN`, else `marcopolo` on PATH.

    Raises:
        BinaryError: MARCOPOLO_BIN names no executable file, or it is unset
            and there is no `marcopolo` on PATH.
    """
    named = os.environ.get("MARCOPOLO_BIN")
    if named:
        path = Path(named)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise BinaryError(f"MARCOPOLO_BIN={named} is not an executable file")
        return path
    found = shutil.which("marcopolo")
    if found is None:
        raise BinaryError(
            "the marcopolo binary is not on PATH and MARCOPOLO_BIN is not set "
            "(cargo install --path . from the repository, or set MARCOPOLO_BIN "
            "to target/release/marcopolo)"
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
