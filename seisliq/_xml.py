"""A guard in front of every XML reader: no entity expansion, no external entities.

StationXML, QuakeML, ShakeMap and NRML files need no entity declarations and no external DTD.
A file that declares entities (the "billion laughs" expansion bomb, external entities reading
local files or URLs) is refused before any parser sees it. An internal DTD of element and
attribute declarations only (as in USGS ShakeMap station lists) is harmless and passes.

The whole document is scanned, in blocks of :data:`BLOCK_BYTES` (memory stays one block
whatever the file's size): an ``<!ENTITY`` declared after any amount of padding is found.

The scan reads the markup as ASCII bytes (NUL bytes removed for UTF-16), so it holds only for
encodings in which ``<`` and ``!ENTITY`` are those bytes. A document whose XML declaration names
another encoding (UTF-7 writes ``<`` as ``+ADw-``, and the parser decodes it back) is refused
before the scan, as is one that starts with a UTF-32 byte-order mark or signature or the EBCDIC
one: :data:`ALLOWED_ENCODINGS`.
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

#: Encodings a document's XML declaration may name (compared without regard to case): those in
#: which every ASCII character is its own byte, or, for UTF-16, its byte and a NUL -- so that the
#: scan sees the markup. ISO-8859-12 was never published.
ALLOWED_ENCODINGS = frozenset(
    ["UTF-8", "UTF-16", "UTF-16LE", "UTF-16BE", "US-ASCII", "ASCII"]
    + [f"ISO-8859-{n}" for n in range(1, 16) if n != 12]
    + [f"WINDOWS-{n}" for n in range(1250, 1259)]
)
#: Bytes in which a document's XML declaration (``<?xml`` to ``?>``) must end [bytes].
DECLARATION_LIMIT = 4096
#: First bytes of a document that its parser would read as UTF-32 or EBCDIC, whatever the
#: declaration says (byte-order marks, then the signatures of ``<`` or ``<?xm``).
_REFUSED_STARTS = (
    (b"\x00\x00\xfe\xff", "UTF-32 (big-endian byte-order mark)"),
    (b"\xff\xfe\x00\x00", "UTF-32 (little-endian byte-order mark)"),
    (b"\x00\x00\x00<", "UTF-32 (big-endian, no byte-order mark)"),
    (b"<\x00\x00\x00", "UTF-32 (little-endian, no byte-order mark)"),
    (b"\x00\x00<\x00", "UTF-32 (byte order 2143)"),
    (b"\x00<\x00\x00", "UTF-32 (byte order 3412)"),
    (b"\x4c\x6f\xa7\x94", "EBCDIC"),
)
_BOMS = (b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff")
_DECLARATION = re.compile(rb"\s*<\?xml\s")
_ENCODING = re.compile(rb"encoding\s*=\s*(?:\"([^\"]*)\"|'([^']*)')")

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
    entities or an external DTD anywhere in the document, or is in an encoding the scan cannot
    read (:data:`ALLOWED_ENCODINGS`); return None otherwise (including for non-XML content)."""
    _check_encoding(_head(source, 2 * DECLARATION_LIMIT + 8), what)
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


def _head(source: str | os.PathLike | bytes | bytearray, size: int) -> bytes:
    """The first ``size`` bytes of the document, as they are."""
    if isinstance(source, bytes | bytearray):
        return bytes(source[:size])
    with open(source, "rb") as fh:
        return fh.read(size)


def _check_encoding(head: bytes, what: str) -> None:
    """Refuse a document that starts like UTF-32 or EBCDIC, or whose XML declaration names an
    encoding outside :data:`ALLOWED_ENCODINGS`, naming it; return None otherwise."""
    for start, name in _REFUSED_STARTS:
        if head.startswith(start):
            raise UnsafeXMLError(
                f"{what}: starts as {name}: refused (the entity scan reads only {_allowed_text()})"
            )
    for bom in _BOMS:
        if head.startswith(bom):
            head = head[len(bom) :]
            break
    head = head.replace(b"\x00", b"")  # UTF-16: the declaration is ASCII between NUL bytes
    if _DECLARATION.match(head) is None:
        return  # no declaration: UTF-8 or UTF-16 by its byte-order mark
    end = head.find(b"?>")
    if end < 0 or end > DECLARATION_LIMIT:
        raise UnsafeXMLError(
            f"{what}: its XML declaration does not end (?>) within {DECLARATION_LIMIT} bytes: "
            "refused"
        )
    declaration = head[:end]
    if b"encoding" not in declaration:
        return
    m = _ENCODING.search(declaration)
    if m is None:
        raise UnsafeXMLError(
            f"{what}: its XML declaration's encoding is not a quoted name: refused"
        )
    name = (m.group(1) if m.group(1) is not None else m.group(2)).decode("ascii", "replace")
    if name.strip().upper() not in ALLOWED_ENCODINGS:
        raise UnsafeXMLError(
            f"{what}: declares the encoding {name!r}: refused (the entity scan reads only "
            f"{_allowed_text()})"
        )


def _allowed_text() -> str:
    """The allowed encodings, in words."""
    return "UTF-8, UTF-16(LE/BE), US-ASCII, ISO-8859-1 to -15 and Windows-1250 to -1258"
