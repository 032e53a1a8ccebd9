"""The XML guard (issue 22 item 6): the whole document is scanned, whatever its size."""

from __future__ import annotations

import re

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


# --- review finding 7: an encoding the scan cannot read gets around it ---------------------

#: A QuakeML event whose title is an internal entity, written in UTF-7: "<" is "+ADw-", so the
#: scan sees no "<!ENTITY" while the parser decodes one.
UTF7_QUAKEML = (
    b'<?xml version="1.0" encoding="UTF-7"?>\n'
    b'+ADw-!DOCTYPE q:quakeml +AFs-+ADw-!ENTITY x "PWNED"+AD4-+AF0-+AD4-\n'
    b'<q:quakeml xmlns="http://quakeml.org/xmlns/bed/1.2"'
    b' xmlns:q="http://quakeml.org/xmlns/quakeml/1.2">'
    b'<eventParameters publicID="smi:x/ep"><event publicID="smi:x/e1">'
    b"<description><text>&x;</text></description>"
    b'<origin publicID="smi:x/o1"><time><value>2011-03-11T05:46:24Z</value></time>'
    b"<latitude><value>38.3</value></latitude><longitude><value>142.4</value></longitude>"
    b"<depth><value>24000</value></depth></origin>"
    b'<magnitude publicID="smi:x/m1"><mag><value>9.0</value></mag></magnitude>'
    b"</event></eventParameters></q:quakeml>\n"
)


def test_the_utf7_bypass_is_real_and_now_refused(tmp_path):
    from obspy import read_events as obspy_read_events

    from seisliq.events import read_events

    path = tmp_path / "utf7.xml"
    path.write_bytes(UTF7_QUAKEML)
    # the case is real: ObsPy (lxml) expands the entity that the byte scan cannot see
    assert obspy_read_events(str(path))[0].event_descriptions[0].text == "PWNED"
    assert _xml._ENTITY.search(UTF7_QUAKEML) is None
    with pytest.raises(
        UnsafeXMLError, match=r"^catalog .*utf7\.xml: declares the encoding 'UTF-7'"
    ):
        read_events(path)


def _declared(encoding: str, quote: str = '"', space: str = "") -> bytes:
    return (
        f"<?xml version={quote}1.0{quote} encoding{space}={space}{quote}{encoding}{quote}?>"
        "<r>a</r>"
    ).encode("ascii")


@pytest.mark.parametrize(
    "encoding", ["UTF-7", "utf-7", "UTF-32", "UTF-32LE", "Shift_JIS", "IBM037", "ISO-8859-12", ""]
)
@pytest.mark.parametrize(("quote", "space"), [('"', ""), ("'", ""), ('"', " \t\n")])
def test_a_declared_encoding_outside_the_list_is_refused_by_name(encoding, quote, space):
    with pytest.raises(UnsafeXMLError) as info:
        check_xml(_declared(encoding, quote, space), "QuakeML q.xml")
    text = str(info.value)
    assert text.startswith(f"QuakeML q.xml: declares the encoding {encoding!r}: refused")
    assert "\n" not in text


@pytest.mark.parametrize("encoding", sorted(_xml.ALLOWED_ENCODINGS))
def test_every_allowed_encoding_passes_in_any_case(encoding):
    assert check_xml(_declared(encoding)) is None
    assert check_xml(_declared(encoding.lower(), "'", " ")) is None


@pytest.mark.parametrize(
    ("start", "name"),
    [
        (b"\x00\x00\xfe\xff", "UTF-32 (big-endian byte-order mark)"),
        (b"\xff\xfe\x00\x00", "UTF-32 (little-endian byte-order mark)"),
    ],
)
def test_a_utf32_byte_order_mark_is_refused(start, name):
    doc = start + "<r/>".encode("utf-32-be" if start[0] == 0 else "utf-32-le")
    with pytest.raises(UnsafeXMLError, match=rf"^x\.xml: starts as {re.escape(name)}: refused"):
        check_xml(doc, "x.xml")


@pytest.mark.parametrize("codec", ["utf-32-le", "utf-32-be", "cp037"])
def test_utf32_and_ebcdic_without_a_mark_are_refused(codec):
    doc = '<?xml version="1.0"?><r/>'.encode(codec)
    with pytest.raises(UnsafeXMLError, match=r"starts as (UTF-32|EBCDIC)"):
        check_xml(doc)


@pytest.mark.parametrize(
    "doc",
    [
        '<?xml version="1.0" encoding="UTF-8"?><r>é</r>'.encode(),
        b"\xef\xbb\xbf" + '<?xml version="1.0" encoding="UTF-8"?><r>é</r>'.encode(),
        '<?xml version="1.0" encoding="UTF-16"?><r>é</r>'.encode("utf-16"),  # with its BOM
        '<?xml version="1.0" encoding="UTF-16BE"?><r/>'.encode("utf-16-be"),
        '<?xml version="1.0" encoding="ISO-8859-1"?><r>é</r>'.encode("latin-1"),
        '<?xml version="1.0" standalone="yes"?><r>é</r>'.encode(),
        "<r>é</r>".encode("utf-16"),  # no declaration
        b"<r>no declaration</r>",
    ],
)
def test_readable_encodings_and_no_declaration_pass(doc, tmp_path):
    assert check_xml(doc) is None
    path = tmp_path / "ok.xml"
    path.write_bytes(doc)
    assert check_xml(path) is None


def test_an_entity_in_an_allowed_encoding_is_still_refused():
    doc = '<?xml version="1.0" encoding="ISO-8859-1"?><!DOCTYPE r [<!ENTITY a "é">]><r/>'
    with pytest.raises(UnsafeXMLError, match="declares XML entities"):
        check_xml(doc.encode("latin-1"))


def test_a_declaration_that_never_ends_or_hides_its_encoding_is_refused():
    long = b'<?xml version="1.0"' + b" " * _xml.DECLARATION_LIMIT + b'encoding="UTF-7"?><r/>'
    with pytest.raises(UnsafeXMLError, match=r"declaration does not end \(\?>\) within 4096"):
        check_xml(long)
    with pytest.raises(UnsafeXMLError, match="encoding is not a quoted name"):
        check_xml(b'<?xml version="1.0" encoding=UTF-7?><r/>')


def test_the_real_shared_xml_files_pass(shared_data):
    paths = sorted(
        [
            *(shared_data / "shakemap").glob("*.xml"),
            *(shared_data / "strong_motion_world").glob("*/*.xml"),
            *(shared_data / "strong_motion").glob("*/*.xml"),
        ]
    )
    assert len(paths) >= 20
    for path in paths:
        assert check_xml(path, str(path)) is None, path
