"""The XML guard (issue 22 item 6): the whole document is scanned, whatever its size."""

from __future__ import annotations

import pytest

from seisliq import _xml
from seisliq._xml import UnsafeXMLError, check_xml

SAFE = b'<?xml version="1.0"?>\n<!DOCTYPE grid [\n<!ATTLIST grid a CDATA #IMPLIED>\n]>\n<grid/>'
ENTITY = b'<!ENTITY lol "lol">'


def test_a_plain_document_and_an_internal_dtd_of_attributes_pass(tmp_path):
    path = tmp_path / "ok.xml"
    path.write_bytes(SAFE)
    assert check_xml(path) is None
    assert check_xml(SAFE) is None
    assert check_xml(b"not xml at all") is None


@pytest.mark.parametrize("padding", [0, 1 << 20, (3 << 20) + 7])
def test_an_entity_after_any_padding_is_refused(tmp_path, padding):
    # the case: an internal entity declared after 1 MiB of padding was expanded
    doc = b'<?xml version="1.0"?>\n<!DOCTYPE r [\n<!--' + b" " * padding + b"-->" + ENTITY
    doc += b"\n]>\n<r>&lol;</r>"
    path = tmp_path / "bomb.xml"
    path.write_bytes(doc)
    with pytest.raises(UnsafeXMLError, match=r"bomb\.xml: declares XML entities"):
        check_xml(path, f"ShakeMap grid {path}")


@pytest.mark.parametrize("offset", range(-10, 3))
def test_a_keyword_cut_by_a_block_boundary_is_found(monkeypatch, offset):
    monkeypatch.setattr(_xml, "BLOCK_BYTES", 64)
    doc = b"<r>" + b"x" * (64 + offset) + ENTITY + b"</r>"
    with pytest.raises(UnsafeXMLError, match="declares XML entities"):
        check_xml(doc)


def test_utf16_markup_is_read_between_its_nul_bytes():
    doc = ('<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE r [<!ENTITY a "b">]><r/>').encode(
        "utf-16"
    )
    with pytest.raises(UnsafeXMLError, match="declares XML entities"):
        check_xml(doc)


@pytest.mark.parametrize("kind", [b"SYSTEM", b"PUBLIC"])
def test_an_external_dtd_is_refused(kind):
    doc = b'<?xml version="1.0"?><!DOCTYPE r ' + kind + b' "file:///etc/passwd"><r/>'
    with pytest.raises(UnsafeXMLError, match="external DTD"):
        check_xml(doc)


def test_a_doctype_whose_head_never_ends_is_refused(monkeypatch):
    monkeypatch.setattr(_xml, "BLOCK_BYTES", 1024)
    doc = b"<!DOCTYPE r " + b"x" * (_xml.DOCTYPE_HEAD_LIMIT + 10)
    with pytest.raises(UnsafeXMLError, match="does not end"):
        check_xml(doc)
    with pytest.raises(UnsafeXMLError, match="does not end"):
        check_xml(b"<!DOCTYPE r ")


def test_system_in_the_document_body_is_not_an_external_dtd():
    # SYSTEM after the DOCTYPE has ended (text of an element) is harmless
    doc = SAFE[:-7] + b"<grid>SYSTEM PUBLIC</grid>"
    assert check_xml(doc) is None
