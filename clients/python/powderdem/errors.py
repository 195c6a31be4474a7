"""Exceptions raised by the client.

A reply whose status is not OK becomes a :class:`ServerError` subclass chosen by its status code,
so callers can ``except powderdem.NotFound`` instead of comparing codes; every one carries the
server's message and the offending field path.
"""

from __future__ import annotations

import builtins
from typing import Optional

from powderdem._proto import service_pb2


class Error(Exception):
    """Base class of everything this package raises on purpose."""


class TimeoutError(Error, builtins.TimeoutError):
    """No reply (or no stream frame) arrived within the timeout.

    The request may still be carried out by the server; a late reply is recognised by its
    request id and dropped, so the client stays usable.
    """


class ProtocolError(Error):
    """The server sent something this client cannot interpret as the expected reply."""


class ServerError(Error):
    """The server answered with a status other than OK.

    ``reply`` is the whole ``Reply``: some refusals carry a result too, e.g. a
    DeadlineExceeded Step's ``reply.step.run`` shows how far the run got.
    """

    def __init__(
        self,
        status: str,
        message: str,
        field_path: str = "",
        request_id: str = "",
        reply: Optional[service_pb2.Reply] = None,
    ) -> None:
        self.status = status
        self.message = message
        self.field_path = field_path
        self.request_id = request_id
        self.reply = reply
        where = f" (field {field_path})" if field_path else ""
        super().__init__(f"{status}: {message}{where}")


class InvalidArgument(ServerError):
    """The request was undecodable, malformed or out of range; ``field_path`` names the field."""


class NotFound(ServerError):
    """Unknown run id, bundled scene or checkpoint."""


class FailedPrecondition(ServerError):
    """The run's state forbids the command (failed, already stepping, ...)."""


class ResourceExhausted(ServerError):
    """A run, particle or message-size limit of the server was reached."""


class DeadlineExceeded(ServerError):
    """A blocking Step's deadline passed first; the run goes on stepping."""


class PermissionDenied(ServerError):
    """Shutdown not allowed, or a path outside the server's data directory."""


class VersionMismatch(ServerError):
    """The server speaks another major protocol version."""


class Unimplemented(ServerError):
    """The server does not know the command."""


class Internal(ServerError):
    """The server failed while handling the request."""


_BY_STATUS: dict[int, type[ServerError]] = {
    service_pb2.STATUS_CODE_INVALID_ARGUMENT: InvalidArgument,
    service_pb2.STATUS_CODE_NOT_FOUND: NotFound,
    service_pb2.STATUS_CODE_FAILED_PRECONDITION: FailedPrecondition,
    service_pb2.STATUS_CODE_RESOURCE_EXHAUSTED: ResourceExhausted,
    service_pb2.STATUS_CODE_DEADLINE_EXCEEDED: DeadlineExceeded,
    service_pb2.STATUS_CODE_PERMISSION_DENIED: PermissionDenied,
    service_pb2.STATUS_CODE_VERSION_MISMATCH: VersionMismatch,
    service_pb2.STATUS_CODE_UNIMPLEMENTED: Unimplemented,
    service_pb2.STATUS_CODE_INTERNAL: Internal,
}

_STATUS_PREFIX = "STATUS_CODE_"


def status_name(code: int) -> str:
    """``STATUS_CODE_NOT_FOUND`` -> ``"NOT_FOUND"``; unknown numbers stay visible as digits."""
    try:
        return service_pb2.StatusCode.Name(code).removeprefix(_STATUS_PREFIX)
    except ValueError:
        return str(code)


def error_from_reply(reply: service_pb2.Reply) -> ServerError:
    """The exception that stands for a non-OK reply."""
    cls = _BY_STATUS.get(reply.status, ServerError)
    return cls(
        status_name(reply.status),
        reply.error.message,
        reply.error.field_path,
        reply.request_id,
        reply,
    )
