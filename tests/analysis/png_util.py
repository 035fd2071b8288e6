"""Shared by the analysis tests: what a written figure is, read from its PNG header."""

import struct

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path):
    """(width, height) in pixels of the PNG at path, or None if it is not a PNG."""
    with open(path, "rb") as fh:
        head = fh.read(24)
    if head[:8] != PNG_MAGIC or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])
