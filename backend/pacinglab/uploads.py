"""What every uploaded file goes through before it is stored: the size limit and its name.

The web service reads at most one byte more than the limit (`pacinglab.api.uploads`); the
services check again, so that a caller other than the web service meets the same limit.
"""

from __future__ import annotations

from pacinglab.errors import UploadTooLarge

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
    """The name of an uploaded file without any folder (`/` or `\\`), at most
    MAX_FILENAME_CHARS long; `default` when it has none."""
    name = (filename or "").replace("\\", "/").rsplit("/", 1)[-1]
    return (name or default)[-MAX_FILENAME_CHARS:]
