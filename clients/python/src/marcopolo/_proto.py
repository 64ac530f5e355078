"""The generated marcopolo.v1 modules, imported once, with an error that
says how to get them when they are missing (a source tree on sys.path
instead of an installed package)."""

try:
    from .v1 import marcopolo_pb2 as pb
    from .v1 import marcopolo_pb2_grpc as rpc
except ImportError as missing:  # pragma: no cover - only without a build
    raise ImportError(
        "marcopolo.v1 stubs are missing: they are generated when the package is "
        "built, so install it (pip install ./clients/python) instead of importing "
        "clients/python/src directly"
    ) from missing

__all__ = ["pb", "rpc"]
