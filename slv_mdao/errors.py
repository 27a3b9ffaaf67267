"""Exceptions raised for bad user input (case files, catalogs, material files)."""

from __future__ import annotations

from typing import Any


class InputError(ValueError):
    """A user-supplied file or value is malformed.

    The message always names the source, the field and the offending value, so that the
    command-line interface can print it as one line (exit code 2, no traceback).

    Parameters
    ----------
    source : str
        The file (or other origin) the value came from.
    field : str
        Dotted name of the field, e.g. ``variables.motor_length.lower``.
    value : Any
        The offending value.
    reason : str
        What is wrong with it.
    """

    def __init__(self, source: str, field: str, value: Any, reason: str) -> None:
        self.source = source
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{source}: field '{field}' = {value!r}: {reason}")

    def __reduce__(self):
        return (type(self), (self.source, self.field, self.value, self.reason))
