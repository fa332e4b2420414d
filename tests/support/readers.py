"""Small readers of what the service writes, as a trainer or a browser reads it: ERG/MRC files
and the file name of a download's Content-Disposition."""

from __future__ import annotations

from email.message import Message
from email.utils import collapse_rfc2231_value

import numpy as np


def read_trainer_file(text: str) -> dict:
    """A small ERG/MRC reader: header keys, the units line and the (minutes, value) rows."""
    header, rows, texts, block = {}, [], [], None
    for line in text.splitlines():
        if line.startswith("[") and line.endswith("]"):
            block = None if line.startswith("[END") else line
            continue
        if block == "[COURSE HEADER]":
            if "=" in line:
                key, value = line.split("=", 1)
                header[key.strip()] = value.strip()
            else:
                header["units"] = line.split()
        elif block == "[COURSE DATA]":
            minutes, value = line.split("\t")
            rows.append((float(minutes), float(value)))
        elif block == "[COURSE TEXT]":
            at_s, message, shown_s = line.split("\t")
            texts.append((float(at_s), message, float(shown_s)))
    return {"header": header, "rows": np.array(rows), "texts": texts}


def disposition_filename(header: str) -> str:
    """The file name a browser saves as: `filename*` (RFC 2231 encoded) where it is given,
    which RFC 6266 § 4.3 prefers, else `filename`."""
    message = Message()
    message["Content-Disposition"] = header
    names = [v for k, v in message.get_params(header="content-disposition") if k == "filename"]
    encoded = [value for value in names if isinstance(value, tuple)]
    return collapse_rfc2231_value(encoded[0] if encoded else names[0])
