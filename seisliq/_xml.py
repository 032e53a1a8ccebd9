"""A guard in front of every XML reader: no entity expansion, no external entities.

StationXML, QuakeML, ShakeMap and NRML files need no entity declarations and no external DTD.
A file that declares entities (the "billion laughs" expansion bomb, external entities reading
local files or URLs) is refused before any parser sees it. An internal DTD of element and
attribute declarations only (as in USGS ShakeMap station lists) is harmless and passes.

The whole document is scanned, in blocks of :data:`BLOCK_BYTES` (memory stays one block
whatever the file's size): an ``<!ENTITY`` declared after any amount of padding is found.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator

__all__ = ["UnsafeXMLError", "check_xml"]

#: Bytes read at a time while scanning a document [bytes].
BLOCK_BYTES = 1 << 20
#: Bytes after ``<!DOCTYPE`` in which its external part (up to ``[`` or ``>``) must end [bytes].
DOCTYPE_HEAD_LIMIT = 1 << 16
#: Bytes kept from the end of one block before the next, so that a keyword cut by a block
#: boundary is still found (longer than the longest keyword, ``<!DOCTYPE``) [bytes].
_OVERLAP = 16

_DOCTYPE = re.compile(rb"<!DOCTYPE", re.IGNORECASE)
_ENTITY = re.compile(rb"<!ENTITY", re.IGNORECASE)
_EXTERNAL = re.compile(rb"\b(SYSTEM|PUBLIC)\b")


class UnsafeXMLError(ValueError):
    """An XML file declares entities or an external DTD."""


def _blocks(source: str | os.PathLike | bytes | bytearray) -> Iterator[bytes]:
    """The document's bytes, NUL bytes removed (UTF-16 files: the markup is ASCII between NUL
    bytes), block by block, each block starting with the last bytes of the one before."""
    tail = b""
    if isinstance(source, bytes | bytearray):
        chunks: Iterator[bytes] = (
            bytes(source[i : i + BLOCK_BYTES]) for i in range(0, len(source), BLOCK_BYTES)
        )
        for chunk in chunks:
            text = tail + chunk.replace(b"\x00", b"")
            yield text
            tail = text[-_OVERLAP:]
        return
    with open(source, "rb") as fh:
        while chunk := fh.read(BLOCK_BYTES):
            text = tail + chunk.replace(b"\x00", b"")
            yield text
            tail = text[-_OVERLAP:]


def check_xml(source: str | os.PathLike | bytes | bytearray, what: str = "XML file") -> None:
    """Raise :class:`UnsafeXMLError` when ``source`` (a path, or the bytes of a file) declares
    entities or an external DTD anywhere in the document; return None otherwise (including
    for non-XML content)."""
    doctype_head: bytes | None = None  # bytes after the first <!DOCTYPE, while collecting
    doctype_done = False
    for text in _blocks(source):
        if _ENTITY.search(text):
            raise UnsafeXMLError(
                f"{what}: declares XML entities: refused (entity expansion and external "
                "entities are never read)"
            )
        if doctype_done:
            continue
        if doctype_head is None:
            m = _DOCTYPE.search(text)
            if m is None:
                continue
            doctype_head = text[m.end() :]
        else:
            doctype_head += text[_OVERLAP:]
        doctype_done = _external_dtd(doctype_head, what)
    if doctype_head is not None and not doctype_done:
        _external_dtd(doctype_head, what, final=True)


def _external_dtd(head: bytes, what: str, final: bool = False) -> bool:
    """Check the part of a DOCTYPE before its internal subset (``[``) or its end (``>``).

    Returns True once that part is complete (and safe); raises when it names an external DTD
    or does not end within :data:`DOCTYPE_HEAD_LIMIT` bytes."""
    if not head:
        return True
    bracket, close = head.find(b"["), head.find(b">")
    ends = [i for i in (bracket, close) if i >= 0]
    if not ends:
        if final or len(head) > DOCTYPE_HEAD_LIMIT:
            raise UnsafeXMLError(
                f"{what}: its DOCTYPE declaration does not end within "
                f"{DOCTYPE_HEAD_LIMIT} bytes: refused"
            )
        return False
    if _EXTERNAL.search(head[: min(ends)]):
        raise UnsafeXMLError(
            f"{what}: refers to an external DTD (SYSTEM/PUBLIC): refused (external entities)"
        )
    return True
