"""The words of a problem document for a JSON request body the service could not read.

The framework answers three ways of sending a body that is not JSON with its own words; each
gets a detail here that says what is wrong and what to do, with its status kept:

- a body that is not valid JSON (422 `validation-error`): the JSON parser's message and where,
  `the request body is not valid JSON: Expecting ',' delimiter at line 1, column 12 (byte 11);
  send one JSON object (check quotes and commas)`; its `errors` entry says the same;
- a body that is not UTF-8 text (400): the first byte that is not, and its position;
- a body sent with no or another `Content-Type` where JSON is expected (422
  `validation-error`): the type it came with, and `Content-Type: application/json` to send.
"""

from __future__ import annotations

from email.message import Message
from typing import Any

from starlette.exceptions import HTTPException
from starlette.requests import Request

JSON_TYPE = "application/json"
_FRAMEWORK_UNREADABLE = "There was an error parsing the body"


def invalid_json_detail(error: dict[str, Any], document: Any) -> str:
    """The detail of the framework's `json_invalid` error: its parser's message and where."""
    message = str((error.get("ctx") or {}).get("error", "it does not parse"))
    loc = error.get("loc", ())
    position = loc[1] if len(loc) > 1 and isinstance(loc[1], int) else None
    where = ""
    if position is not None:
        text = document if isinstance(document, str) else ""
        line = text.count("\n", 0, position) + 1
        column = position - (text.rfind("\n", 0, position) + 1) + 1
        where = f" at line {line}, column {column} (character {position})"
    return (
        f"the request body is not valid JSON: {message}{where}; send one JSON object "
        "(check the quotes, commas and brackets there)"
    )


def wrong_content_type_detail(request: Request, issues: list[dict[str, Any]]) -> str | None:
    """The detail of a JSON body sent without a JSON `Content-Type`, which the framework keeps
    as bytes and then reports as "not a valid dictionary"; None for any other error."""
    if len(issues) != 1 or list(issues[0].get("loc", ())) != ["body"]:
        return None
    if not isinstance(issues[0].get("input"), bytes | bytearray):
        return None
    sent = request.headers.get("content-type")
    if sent and _is_json(sent):
        return None
    came = f"Content-Type {sent.split(';', 1)[0].strip()}" if sent else "no Content-Type"
    return (
        f"the request body came with {came}, and this route reads JSON; send the body as JSON "
        f"with the header Content-Type: {JSON_TYPE}"
    )


def unreadable_body_detail(error: HTTPException) -> str | None:
    """The detail of the framework's 400 for a body it could not parse: for bytes that are not
    UTF-8, the first one and where; None for a 400 of another kind."""
    if error.status_code != 400 or error.detail != _FRAMEWORK_UNREADABLE:
        return None
    cause = error.__cause__
    if isinstance(cause, UnicodeDecodeError):
        byte = cause.object[cause.start : cause.start + 1].hex()
        return (
            f"the request body is not UTF-8 text: byte 0x{byte} at position {cause.start} is not "
            "UTF-8; send JSON encoded as UTF-8"
        )
    return (
        "the request body could not be read; send JSON with Content-Type: application/json, "
        "or a form as multipart/form-data where the route takes a file"
    )


def _is_json(content_type: str) -> bool:
    """JSON as the framework reads it: application/json or application/*+json."""
    message = Message()
    message["content-type"] = content_type
    media_type = message.get_content_type()
    return media_type == JSON_TYPE or (
        media_type.startswith("application/") and media_type.endswith("+json")
    )
