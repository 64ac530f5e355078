"""The `marcopolo` command of a wheel that carries the server binary: it
replaces itself with `marcopolo/_bin/marcopolo` (os.execv), so arguments,
standard streams, signals and the exit status are the binary's own.

It lives outside the `marcopolo` package on purpose: importing that
package loads grpc and NumPy, which would cost every command a second;
this finds the package's folder without running it."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path


def bundled() -> Path | None:
    """`marcopolo/_bin/marcopolo` of the installed package, if it is there."""
    spec = importlib.util.find_spec("marcopolo")
    if spec is None or not spec.submodule_search_locations:
        return None
    for folder in spec.submodule_search_locations:
        path = Path(folder) / "_bin" / "marcopolo"
        if path.is_file() and os.access(path, os.X_OK):
            return path
    return None


def main() -> None:
    binary = bundled()
    if binary is None:
        sys.stderr.write(
            "marcopolo: this install of marcopolo-tracking has lost its bundled binary "
            "(marcopolo/_bin/marcopolo); reinstall it: pip install --force-reinstall marcopolo-tracking\n"
        )
        sys.exit(127)
    # argv[0] as typed: the binary names itself by it in its usage lines.
    os.execv(binary, [sys.argv[0], *sys.argv[1:]])


if __name__ == "__main__":
    main()
