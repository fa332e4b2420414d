"""The base of every JSON request body the API reads: a key it does not know is refused.

A misspelt key (`"option"` for `"options"`, `"wind_mps"` for `"wind_speed_mps"`) would
otherwise be dropped and the request done with the default, which looks like success. Every
request model forbids extra keys (`additionalProperties: false` in the OpenAPI document), and
the refusal names the key, the nearest known key and the keys the object takes:
`unknown key 'option'; did you mean options? (known: athlete_id, course_id, options)`, at
`loc` `["body", "option"]` (under the list item or nested object it is in).

A number is a JSON number: `true`, `false` and text such as `"50"` are refused where a field
takes only numbers (`smoothing_m: false` would otherwise be read as 0 and `"5"` as 5), with
`a number is needed, not true` at the field's `loc`. Form fields and query values are text and
are parsed as numbers by their own declarations; `true` and `false` are not numbers there either.
"""

from __future__ import annotations

import difflib
import functools
import types
import typing
from typing import Any, get_args, get_origin

from pydantic import (
    BaseModel,
    ConfigDict,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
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


NOT_A_NUMBER = "number_type"
"""The error type of a boolean or a text where a field takes only numbers."""


class NumbersAreNumbers(BaseModel):
    """A model whose numeric fields take JSON numbers only: a boolean or a text given to a field
    whose type admits numbers (and neither booleans nor text) is refused, where pydantic's lax
    mode would read `false` as 0 and `"5"` as 5. Lists and tuples of numbers are checked item
    by item."""

    @field_validator("*", mode="before")
    @classmethod
    def _numbers_are_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        field = cls.model_fields.get(info.field_name or "")
        if field is not None and _not_a_number(field.annotation, value):
            raise PydanticCustomError(
                NOT_A_NUMBER,
                "a number is needed, not {given}: write it as a JSON number, without quotes",
                {"given": _shown(value)},
            )
        return value


def _shown(value: Any) -> str:
    """A refused value in JSON's words: `true`, `false`, or the text in quotes."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"the text {value[:40]!r}"
    return "a list holding " + ", ".join(_shown(item) for item in value if _is_text_or_bool(item))


def _is_text_or_bool(value: Any) -> bool:
    return isinstance(value, bool | str)


def _not_a_number(annotation: Any, value: Any) -> bool:
    """Whether `value` is a boolean or a text given where `annotation` takes only numbers
    (or None), or a list of them holding one."""
    if isinstance(value, list | tuple):
        items = _item_type(annotation)
        return items is not None and any(_not_a_number(items, item) for item in value)
    return _is_text_or_bool(value) and numbers_only(annotation)


@functools.cache
def _leaves(annotation: Any) -> frozenset[Any]:
    """The plain types a (possibly Optional, Union or Annotated) annotation admits."""
    origin = get_origin(annotation)
    if origin is typing.Annotated:
        return _leaves(get_args(annotation)[0])
    if origin is typing.Union or origin is types.UnionType:
        return frozenset().union(*(_leaves(arg) for arg in get_args(annotation)))
    return frozenset({origin or annotation})


def numbers_only(annotation: Any) -> bool:
    """Whether `annotation` takes only numbers (int or float), or None."""
    leaves = _leaves(annotation) - {type(None)}
    return bool(leaves) and leaves <= {int, float}


def _item_type(annotation: Any) -> Any | None:
    """The item type of a list (or homogeneous tuple) annotation, if it is one."""
    for member in (annotation, *get_args(annotation)):
        if get_origin(member) is typing.Annotated:
            member = get_args(member)[0]
        if get_origin(member) in (list, tuple) and get_args(member):
            return get_args(member)[0]
    return None


class RequestBody(NumbersAreNumbers):
    """A request body (or an object inside one) that refuses unknown keys by name and takes
    only numbers where it takes numbers."""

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
