"""gRPC across `fork()`: whether a forked child of this process can open
connections of its own.

grpcio reads `GRPC_ENABLE_FORK_SUPPORT` once, when it is first imported;
without it a child forked after the parent used gRPC shares the parent's
poller, and its calls fail (UNAVAILABLE, "Socket operation on non-socket").
Importing marcopolo turns it on unless the environment says otherwise or
grpc came first; `check()` then names the cause in a forked env instead of
that error."""

from __future__ import annotations

import os
import sys

_TRUE = ("yes", "true", "1")

#: Whether grpc was imported before marcopolo (then the setting is grpc's as it was).
_GRPC_FIRST = "grpc" in sys.modules
if not _GRPC_FIRST:
    os.environ.setdefault("GRPC_ENABLE_FORK_SUPPORT", "true")
#: Whether grpcio runs with fork support in this process.
SUPPORTED = os.environ.get("GRPC_ENABLE_FORK_SUPPORT", "").lower() in _TRUE


def check() -> None:
    """In a forked child: raise if its gRPC cannot connect anew."""
    if SUPPORTED:
        return
    cause = "grpc was imported before marcopolo" if _GRPC_FIRST else "GRPC_ENABLE_FORK_SUPPORT is set off"
    raise RuntimeError(
        f"this env was copied into a forked process, where gRPC cannot connect ({cause}): import "
        "marcopolo before grpc, set GRPC_ENABLE_FORK_SUPPORT=true, or start workers with 'spawn' "
        "or 'forkserver' (the env then travels by pickle)"
    )
