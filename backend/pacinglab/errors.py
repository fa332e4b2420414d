"""Errors shared by every layer.

Two families. `InputError` is bad input (400/422); `ServiceError` is what the service layer
refuses for another reason, each mapped by the HTTP layer to its status: `NotFound` 404,
`Forbidden` 403, `Conflict` 409, `AuthenticationFailed` 401, `QueueFull` 429,
`PreconditionFailed` 412, `PreconditionRequired` 428.

`InputError` is a problem with what a person gave us (a file, a number, an option). Its message
says what is wrong and what to do; the CLI prints it on one line and exits 2, the web service
answers it with a 4xx problem document.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input: the message is shown to the user as it is."""


class FieldError(InputError):
    """Bad value of one named input field.

    `loc` says where the field is in what the user gave: `("options", "w0_j")` for a solve
    option, the same path the API's problem document reports under `errors[].loc` (after
    `part`). The message names the field, its value and what it may be.

    `part` is where the field is in an HTTP request: `body` (a JSON key or a form field),
    `query` (`?segments=`) or `path` (`/protocols/{name}`); the problem document's `loc`
    starts with it, as the framework's own validation errors do.
    """

    def __init__(self, message: str, *, loc: tuple[str | int, ...], part: str = "body") -> None:
        super().__init__(message)
        self.loc = loc
        self.part = part

    def within(self, *prefix: str | int, message: str | None = None) -> FieldError:
        """The same error one level out: `loc` prefixed, the message optionally reworded."""
        return FieldError(
            str(self) if message is None else message, loc=(*prefix, *self.loc), part=self.part
        )


class UploadTooLarge(InputError):
    """An uploaded file over the size limit (the web service answers it with 413)."""


class ServiceError(Exception):
    """Base of the service errors; `str(error)` is the message for the user."""


class NotFound(ServiceError):
    """The resource does not exist, or the user may not know that it exists."""


class Forbidden(ServiceError):
    """The user can see the resource but their role does not allow this action."""


class Conflict(ServiceError):
    """The action clashes with the current state (an email already registered, a test not done)."""


class PreconditionFailed(ServiceError):
    """`If-Match` names a version of the resource that is no longer the current one: someone
    changed it since the client read it (RFC 9110 §13.1.1)."""


class PreconditionRequired(ServiceError):
    """A write that must say which version it replaces came without `If-Match` (RFC 6585
    §3)."""


class AuthenticationFailed(ServiceError):
    """Wrong email or password, or an unknown or revoked API token."""


class QueueFull(ServiceError):
    """The user already has as many jobs queued as they may; `retry_after_s` says when to
    try again (the HTTP layer's 429 with `Retry-After`)."""

    def __init__(self, message: str, *, retry_after_s: int) -> None:
        super().__init__(message)
        self.retry_after_s = retry_after_s
