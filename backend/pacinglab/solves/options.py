"""The solve options described for people: what the new-solve form shows of each option of
`SolveOptions` (its label, unit, range, default, help and group), read from the model itself.

Each option's words are declared beside its field (`pacinglab.solves.schemas`, the schema's
`title` and `x-` keys), its range is `pacinglab.ranges.RANGES`' and its default the model's,
so a new field of `SolveOptions` is described, and shown in the form, with nothing else to
change. `GET /api/v1/solve-options` serves `OPTIONS_DESCRIPTION`.
"""

from __future__ import annotations

import types
from typing import Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Field

from pacinglab.solves.schemas import OPTION_GROUPS, SolveOptions

OptionType = Literal["number", "integer", "boolean", "choice"]


class OptionChoice(BaseModel):
    """One value a choice or a switch takes, with the words the form gives it."""

    value: bool | str = Field(description="The value sent in `options`.")
    label: str = Field(description="What the form calls it.")


class SolveOptionRead(BaseModel):
    """One solve option as the new-solve form shows it."""

    key: str = Field(description="Its key in a solve's `options`.")
    label: str = Field(description="Its name in words, without the unit.")
    unit: str = Field(description='Its SI unit ("m/s", "s", "W", "J", ...); "" for a count.')
    type: OptionType = Field(
        description="`number`, `integer` (a whole number), `boolean` or `choice` (one of "
        "`choices`)."
    )
    minimum: float | None = Field(description="The least value taken; null: no fixed one.")
    maximum: float | None = Field(
        description="The largest value taken; null: none fixed (the athlete's AWC, the course's "
        "length bound it)."
    )
    default: float | bool | str | None = Field(
        description="The value a solve takes when the option is not given; null: the words of "
        "`help` say what then."
    )
    help: str | None = Field(description="One line for the person filling the form.")
    group: str = Field(description="The `key` of its group in `groups`.")
    choices: list[OptionChoice] | None = Field(
        description="The values of a `boolean` or a `choice`, in the form's order."
    )


class OptionGroupRead(BaseModel):
    """A group of options of the new-solve form, in the form's order."""

    key: str = Field(description="The group's key, as each option's `group` names it.")
    title: str | None = Field(description="Its heading; null for the form's main options.")


class SolveOptionsDescription(BaseModel):
    """Every solve option, in a stable order (the model's), and the form's groups of them."""

    options: list[SolveOptionRead]
    groups: list[OptionGroupRead]


def _option_type(annotation: Any) -> OptionType:
    """The type of an option's annotation, its null aside (`float | None` is a number)."""
    if get_origin(annotation) in (Union, types.UnionType):
        (annotation,) = [arg for arg in get_args(annotation) if arg is not type(None)]
    return {float: "number", int: "integer", bool: "boolean", str: "choice"}[annotation]


def describe_options() -> SolveOptionsDescription:
    """The description of every field of `SolveOptions`, from its JSON schema (title, range,
    `x-` keys) and its default."""
    properties = SolveOptions.model_json_schema()["properties"]
    options = []
    for key, field in SolveOptions.model_fields.items():
        schema = properties[key]
        options.append(
            SolveOptionRead(
                key=key,
                label=schema["title"],
                unit=schema["x-unit"],
                type=_option_type(field.annotation),
                minimum=schema.get("minimum"),
                maximum=schema.get("maximum"),
                default=field.default,
                help=schema["x-help"],
                group=schema["x-group"],
                choices=schema.get("x-choices"),
            )
        )
    groups = [OptionGroupRead(key=key, title=title) for key, title in OPTION_GROUPS.items()]
    return SolveOptionsDescription(options=options, groups=groups)


OPTIONS_DESCRIPTION = describe_options()
"""The solve options' description, made once: it changes only with the code."""
