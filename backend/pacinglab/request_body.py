"""The base of every JSON request body the API reads: a key it does not know is refused.

A misspelt key (`"option"` for `"options"`, `"wind_mps"` for `"wind_speed_mps"`) would
otherwise be dropped and the request done with the default, which looks like success. Every
request model forbids extra keys (`additionalProperties: false` in the OpenAPI document), and
the refusal names the key, the nearest known key and the keys the object takes:
`unknown key 'option'; did you mean options? (known: athlete_id, course_id, options)`, at
`loc` `["body", "option"]` (under the list item or nested object it is in).
"""

from __future__ import annotations

import difflib
from typing import Any, get_args

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError
from pydantic_core.core_schema import ErrorType

UNKNOWN_KEY = "extra_forbidden"
"""The error type of an unknown key: pydantic's own, with our words."""
_UNKNOWN_KEY_MESSAGE = "unknown key '{key}'{hint} (known: {known})"
_BUILTIN_TYPES = frozenset(get_args(ErrorType))


def unknown_key_words(key: str, known: list[str]) -> dict[str, str]:
    """The context of the refusal of `key` in an object that takes `known`: the nearest known
    key as a hint, and the known keys."""
    close = difflib.get_close_matches(key, known, n=1)
    return {
        "key": key,
        "hint": f"; did you mean {close[0]}?" if close else "",
        "known": ", ".join(known),
    }


class RequestBody(BaseModel):
    """A request body (or an object inside one) that refuses unknown keys by name."""

    model_config = ConfigDict(extra="forbid")

    @model_validator(mode="wrap")
    @classmethod
    def _unknown_keys_named(cls, data: Any, handler: Any) -> Any:
        try:
            return handler(data)
        except ValidationError as error:
            issues = error.errors()
            if not any(
                issue["type"] == UNKNOWN_KEY or any(map(_is_wrapper_tag, issue["loc"]))
                for issue in issues
            ):
                raise
            known = [name for name, field in cls.model_fields.items() if not field.exclude]
            details = [_named(issue, known) for issue in issues]
            raise ValidationError.from_exception_data(error.title, details) from None


def _named(issue: Any, known: list[str]) -> InitErrorDetails:
    """One error of a validation as it is raised again: an unknown key of this object (a loc
    of one part) with its words; one of a nested object with the words it got there."""
    loc = tuple(part for part in issue["loc"] if not _is_wrapper_tag(part))
    context = issue.get("ctx") or {}
    if issue["type"] == UNKNOWN_KEY:
        if len(loc) == 1:
            context = unknown_key_words(str(loc[0]), known)
        if "known" in context:
            error_type = PydanticCustomError(UNKNOWN_KEY, _UNKNOWN_KEY_MESSAGE, context)
            return InitErrorDetails(type=error_type, loc=loc, input=issue["input"])
    if issue["type"] in _BUILTIN_TYPES:
        if context:
            return InitErrorDetails(type=issue["type"], loc=loc, input=issue["input"], ctx=context)
        return InitErrorDetails(type=issue["type"], loc=loc, input=issue["input"])
    custom = PydanticCustomError(issue["type"], issue["msg"])
    return InitErrorDetails(type=custom, loc=loc, input=issue["input"])


def _is_wrapper_tag(part: Any) -> bool:
    """The tag a union gives a member that is a request body: the name of this validator,
    not of the model, so it says nothing to the reader and is left out of `loc`."""
    return isinstance(part, str) and part.startswith("function-wrap[_unknown_keys_named")
