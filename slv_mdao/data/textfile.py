"""Reading the user's text files (case files, catalogs): UTF-8, regular, not huge.

One function, :func:`read_text`, reads every file a user hands the program, so that a
case file and a catalog behave the same: the path must be a regular file (not a folder,
a device such as ``/dev/zero`` or a pipe), at most :data:`MAX_BYTES` long (checked before
reading), free of NUL bytes (a binary file is "not a text file") and UTF-8. A UTF-8 byte
order mark, which Excel writes at the start of CSV files, is accepted and dropped. A byte
that is not UTF-8 is named by its offset and line, with the advice to save the file as
UTF-8; the file's content itself is never echoed.
"""

from __future__ import annotations

import stat
from pathlib import Path

from slv_mdao.errors import InputError

#: Largest file read (bytes): a case file or a catalog is a few kilobytes.
MAX_BYTES = 1_000_000


def read_text(path: str | Path, field: str, source: str | None = None) -> str:
    """The text of a user's file, validated.

    Parameters
    ----------
    path : str or Path
        The file.
    field : str
        Field named in an error (``file`` for a case, ``catalog.file`` for a catalog).
    source : str or None
        Source named in an error (default: the path).

    Returns
    -------
    str
        The decoded text, without a byte order mark.

    Raises
    ------
    InputError
        For a path that is missing, not a regular file, too large, binary or not UTF-8.
    """
    p = Path(path)
    src = source or str(p)
    try:
        st = p.stat()
    except OSError as exc:
        raise InputError(src, field, str(p), f"cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a device or pipe"
        raise InputError(src, field, str(p), f"is {kind}, not a regular file")
    if st.st_size > MAX_BYTES:
        raise InputError(
            src,
            field,
            str(p),
            f"is {st.st_size:,} bytes; a case or catalog file is at most {MAX_BYTES:,}",
        )
    try:
        with p.open("rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise InputError(src, field, str(p), f"cannot be read ({exc.strerror})") from None
    if len(data) > MAX_BYTES:  # grew while being read
        raise InputError(src, field, str(p), f"is larger than {MAX_BYTES:,} bytes")
    if b"\x00" in data:
        raise InputError(
            src, field, str(p), f"is not a text file (NUL byte at offset {data.index(0)})"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(
            src,
            field,
            str(p),
            f"is not UTF-8 (byte 0x{data[exc.start]:02x} at offset {exc.start}, line {line}); "
            "save it as UTF-8",
        ) from None
