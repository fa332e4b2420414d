"""What every uploaded file goes through before it is stored: the size limit, its name, and
the field its refusal names.

The web service reads at most one byte more than the limit (`pacinglab.api.uploads`); the
services check again, so that a caller other than the web service meets the same limit.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from pacinglab.errors import FieldError, InputError, UploadTooLarge
from pacinglab.text import clean_name

UPLOAD_FIELD = "file"
"""The form field an upload comes in (`POST /courses`, `POST /athletes/{id}/tests`)."""

MAX_FILENAME_CHARS = 255
"""The longest file name kept (the end of a longer one, where its extension is)."""


def too_large_message(limit_bytes: int, what: str) -> str:
    """'big.fit is over the limit of 20 MB; upload a smaller file'."""
    return f"{what} is over the limit of {limit_bytes / 1e6:g} MB; upload a smaller file"


def check_upload_size(size_bytes: int, limit_bytes: int | None, what: str) -> None:
    """UploadTooLarge naming `what` when `size_bytes` is over `limit_bytes` (None: no limit)."""
    if limit_bytes is not None and size_bytes > limit_bytes:
        raise UploadTooLarge(too_large_message(limit_bytes, what))


def clean_filename(filename: str | None, default: str) -> str:
    """The name of an uploaded file without any folder (`/` or `\\`) and without invisible
    characters (`pacinglab.text.clean_name`: a right-to-left override cannot make `ride.exe`
    show as another extension), at most MAX_FILENAME_CHARS long; `default` when nothing is
    left."""
    name = clean_name(filename).replace("\\", "/").rsplit("/", 1)[-1]
    return clean_name(name[-MAX_FILENAME_CHARS:]) or default


@contextmanager
def refusing_the_file() -> Iterator[None]:
    """An InputError inside, a file that cannot be read, becomes a FieldError at the upload's
    form field (`UPLOAD_FIELD`), so that the refusal names the field; a FieldError of another
    field and UploadTooLarge (a 413) pass unchanged."""
    try:
        yield
    except (FieldError, UploadTooLarge):
        raise
    except InputError as error:
        raise FieldError(str(error), loc=(UPLOAD_FIELD,)) from None
