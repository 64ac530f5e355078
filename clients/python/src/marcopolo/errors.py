"""The exceptions of the marcopolo package: what the service refused
(`ServiceError`, with the gRPC code and the field it named), no server at
the address (`NoServerError`, a `ServiceError`) and what went wrong
running the marcopolo binary (`BinaryError`).

Bad arguments found on the Python side, before anything is sent, are
plain `ValueError` / `TypeError` naming the argument."""

from __future__ import annotations

import grpc
from google.rpc import error_details_pb2
from grpc_status import rpc_status


class ServiceError(Exception):
    """A call that ended with a gRPC status other than OK.

    Attributes:
        code: the gRPC status code (`grpc.StatusCode.INVALID_ARGUMENT`, ...).
        message: the status message; for a refused snapshot it names the
            field (`sensors[2].radius: must be greater than 0, got -1`).
        field: the field the status details name: a `google.rpc.BadRequest`
            violation's field, or a `google.rpc.QuotaFailure` violation's
            subject (the field to change); None when the status has neither.
        description: that violation's description (the problem, or the
            limit), or None.
    """

    def __init__(
        self,
        code: grpc.StatusCode,
        message: str,
        field: str | None = None,
        description: str | None = None,
    ) -> None:
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.field = field
        self.description = description

    def __reduce__(self) -> tuple[type[ServiceError], tuple[object, ...]]:
        # Pickled whole (a process pool sends it back to its parent).
        return (type(self), (self.code, self.message, self.field, self.description))

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError) -> ServiceError:
        """The status of a failed grpcio call, with its details decoded."""
        code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
        message = error.details() if hasattr(error, "details") else str(error)
        field, description = _violation(error)
        return cls(code, message or "", field, description)


class NoServerError(ServiceError):
    """No server answered at the client's address: the connection was
    refused, the host name did not resolve, or nothing connected before the
    call's deadline. Its message says so and what to do:
    `no marcopolo server at 127.0.0.1:50051 — start `marcopolo serve`, or
    use server="local"`.

    Attributes:
        address: the address (several: comma-separated) nobody answered at.
        code: UNAVAILABLE or DEADLINE_EXCEEDED, as gRPC reported it.
        reason: gRPC's own words ("failed to connect to all addresses; ...").
    """

    def __init__(self, address: str, code: grpc.StatusCode, reason: str) -> None:
        message = f'no marcopolo server at {address} — start `marcopolo serve`, or use server="local"'
        super().__init__(code, message)
        # The message alone: the status code is not what went wrong.
        Exception.__init__(self, message)
        self.address = address
        self.reason = reason

    def __reduce__(self) -> tuple[type[NoServerError], tuple[object, ...]]:
        return (type(self), (self.address, self.code, self.reason))


def _violation(error: grpc.RpcError) -> tuple[str | None, str | None]:
    """The first BadRequest or QuotaFailure violation in the status details."""
    try:
        status = rpc_status.from_call(error)
    except (ValueError, AttributeError):
        # Details that disagree with the status line, or no call to read:
        # the code and message still stand.
        return None, None
    if status is None:
        return None, None
    for detail in status.details:
        if detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            detail.Unpack(bad)
            if bad.field_violations:
                v = bad.field_violations[0]
                return v.field, v.description
        if detail.Is(error_details_pb2.QuotaFailure.DESCRIPTOR):
            quota = error_details_pb2.QuotaFailure()
            detail.Unpack(quota)
            if quota.violations:
                v = quota.violations[0]
                return v.subject, v.description
    return None, None


class BinaryError(RuntimeError):
    """The marcopolo binary is missing, or a command of it failed (the
    message then holds its exit status and stderr)."""
