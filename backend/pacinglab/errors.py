"""Errors shared by every layer.

`InputError` is a problem with what a person gave us (a file, a number, an option). Its message
says what is wrong and what to do; the CLI prints it on one line and exits 2, the web service
answers it with a 4xx problem document.
"""


class InputError(ValueError):
    """Bad user input: the message is shown to the user as it is."""


class UploadTooLarge(InputError):
    """An uploaded file over the size limit (the web service answers it with 413)."""
