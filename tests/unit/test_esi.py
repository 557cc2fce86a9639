"""ESI files (ETG.2000): the shipped drive's and terminal's read back as written, a rig file's
SubDevice takes its identity from one, and a bad file gets a message naming it and what is
wrong, not a traceback."""

from __future__ import annotations

import pytest

from vivrig.bus.config import SubDevice
from vivrig.bus.esi import read_esi
from vivrig.errors import ConfigError
from vivrig.shipped import find

ESI = find("vcta-bus/rig.toml").parent / "esi"


def test_the_shipped_drive_esi_reads_its_identity_and_pdos():
    d = read_esi(ESI / "vivrig-drive.xml")
    assert (d.vendor, d.product, d.revision) == (0x0F1D, 0x04020209, 0x00020000)
    assert d.order == "VR-402-ESI" and not d.fixed
    # the CSV RxPDO assigned by default, the CSP one offered, fixed, and not assigned
    assert [(p.index, p.sm, p.fixed) for p in d.rx] == [(0x1600, 2, False), (0x1601, None, True)]
    assert [p.index for p in d.assigned("rx")] == [0x1600]
    assert [e.mapping for e in d.rx[0].entries] == [0x6040_0010, 0x60FF_0020, 0x6060_0008]
    assert [e.mapping for e in d.tx[0].entries] == [
        0x6041_0010,
        0x6064_0020,
        0x606C_0020,
        0x603F_0010,
        0x6061_0008,
    ]


def test_the_shipped_terminal_esi_has_a_status_and_a_value_per_channel():
    a = read_esi(ESI / "vivrig-ai4.xml")
    assert (a.vendor, a.product) == (0x0F1D, 0x00310004) and a.rx == ()
    assert [[e.mapping for e in p.entries] for p in a.tx] == [
        [(0x6000 + 0x10 * n) << 16 | 0x0110, (0x6000 + 0x10 * n) << 16 | 0x1110] for n in range(4)
    ]


def test_a_subdevice_takes_its_identity_from_its_esi_and_a_contradiction_is_named():
    s = SubDevice(position=0, esi="vivrig-drive.xml")
    assert s.identity(ESI, "drive") == (0x0F1D, 0x04020209)
    with pytest.raises(
        ConfigError, match=r"backend.drive.vendor = 0x00000001, but its ESI .* says 0x00000f1d"
    ):
        SubDevice(position=0, vendor=1, esi="vivrig-drive.xml").identity(ESI, "drive")
    with pytest.raises(ValueError, match="give vendor and product, or esi"):
        SubDevice(position=0, vendor=1)


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("<EtherCATInfo><Vendor><Id>#x1</Id>", "not a well-formed ESI (XML) file"),
        ("<Info/>", "the root element is <Info>"),
        ("<EtherCATInfo><Vendor><Id>#xZZ</Id></Vendor></EtherCATInfo>", "<Vendor><Id> = '#xZZ'"),
        ("<EtherCATInfo><Vendor><Id>1</Id></Vendor></EtherCATInfo>", "no <Descriptions><Devices><Device>"),
        (
            "<EtherCATInfo><Vendor><Id>1</Id></Vendor><Descriptions><Devices><Device><Type ProductCode='#x2'/>"
            "<RxPdo><Index>#x1600</Index><Entry><Index>#x6040</Index></Entry></RxPdo>"
            "</Device></Devices></Descriptions></EtherCATInfo>",
            "<RxPdo> 0x1600 <Entry> has no <BitLen>",
        ),
        (
            "<EtherCATInfo><Vendor><Id>1</Id></Vendor><Descriptions><Devices>"
            "<Device><Type ProductCode='#x2'/></Device><Device><Type ProductCode='#x3'/></Device>"
            "</Devices></Descriptions></EtherCATInfo>",
            "describes 2 devices (0x00000002, 0x00000003); name the product",
        ),
    ],
)
def test_a_bad_esi_file_is_named_with_what_is_wrong(tmp_path, text, named):
    f = tmp_path / "bad.xml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        read_esi(f)
    assert named in str(err.value) and str(f) in str(err.value)
    with pytest.raises(ConfigError, match="no such ESI file"):
        read_esi(tmp_path / "none.xml")
