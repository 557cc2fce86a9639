//! The SII EEPROM image a SubDevice presents (ETG.1000.6 §5.4, ETG.2010): the identity and
//! mailbox words a MainDevice reads first, then the categories it configures from: strings,
//! general (CoE details, name), FMMU usage, sync managers and the PDOs with their entries.

/// One PDO entry as the SII and the PDO mapping objects state it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PdoEntry {
    pub index: u16,
    pub sub: u8,
    pub bits: u8,
    /// CoE data type (0x0002 INT8, 0x0003 INT16, 0x0004 INT32, 0x0006 UINT16, 0x0007 UINT32).
    pub data_type: u8,
    pub name: &'static str,
}

#[derive(Clone, Debug)]
pub struct Pdo {
    pub index: u16,
    /// The sync manager it is assigned to (2 outputs, 3 inputs).
    pub sm: u8,
    pub name: &'static str,
    pub entries: Vec<PdoEntry>,
}

/// A sync manager as the SII declares it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SmSpec {
    pub start: u16,
    pub len: u16,
    pub control: u8,
    /// 1 mailbox out (MainDevice to SubDevice), 2 mailbox in, 3 process data out, 4 in.
    pub kind: u8,
}

#[derive(Clone, Debug)]
pub struct Identity {
    pub vendor: u32,
    pub product: u32,
    pub revision: u32,
    pub serial: u32,
    pub name: &'static str,
    pub order: &'static str,
    pub group: &'static str,
}

pub const MBX_OUT: u16 = 0x1000;
pub const MBX_IN: u16 = 0x1080;
pub const MBX_LEN: u16 = 128;
pub const PD_OUT: u16 = 0x1100;
pub const PD_IN: u16 = 0x1180;

/// CRC-8 over the first seven words (polynomial x⁸+x²+x+1, preset 0xFF, not reflected), which
/// an ESC checks when it loads its configuration area.
pub fn crc8(bytes: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x07
            } else {
                crc << 1
            };
        }
    }
    crc
}

fn category(out: &mut Vec<u8>, kind: u16, mut body: Vec<u8>) {
    if body.len() % 2 == 1 {
        body.push(0);
    }
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&((body.len() / 2) as u16).to_le_bytes());
    out.extend_from_slice(&body);
}

/// The whole image, in bytes (word address w is at byte 2w).
pub fn image(id: &Identity, sms: &[SmSpec], rx: &[Pdo], tx: &[Pdo]) -> Vec<u8> {
    // string 1 is the name: SOEM names a SubDevice by it, ethercrab by the general category's index
    let mut strings: Vec<&str> = vec![id.name, id.group, id.order];
    let mut string_index = |s: &'static str| -> u8 {
        match strings.iter().position(|x| *x == s) {
            Some(i) => i as u8 + 1,
            None => {
                strings.push(s);
                strings.len() as u8
            }
        }
    };
    let pdo_bodies: Vec<(u16, Vec<u8>)> = [(51u16, rx), (50u16, tx)]
        .iter()
        .map(|(kind, pdos)| {
            let mut b = Vec::new();
            for p in pdos.iter() {
                b.extend_from_slice(&p.index.to_le_bytes());
                b.push(p.entries.len() as u8);
                b.push(p.sm);
                b.push(0); // synchronization: none beyond the sync manager's own
                b.push(string_index(p.name));
                b.extend_from_slice(&0u16.to_le_bytes());
                for e in &p.entries {
                    b.extend_from_slice(&e.index.to_le_bytes());
                    b.push(e.sub);
                    b.push(string_index(e.name));
                    b.push(e.data_type);
                    b.push(e.bits);
                    b.extend_from_slice(&0u16.to_le_bytes());
                }
            }
            (*kind, b)
        })
        .collect();

    let mut w = vec![0u8; 0x80];
    let put16 = |w: &mut Vec<u8>, word: usize, v: u16| {
        w[2 * word..2 * word + 2].copy_from_slice(&v.to_le_bytes())
    };
    let put32 = |w: &mut Vec<u8>, word: usize, v: u32| {
        w[2 * word..2 * word + 4].copy_from_slice(&v.to_le_bytes())
    };
    put16(&mut w, 0x00, 0x0005); // PDI control: digital I/O-free SPI-like PDI, emulated
    let crc = crc8(&w[0..14]);
    put16(&mut w, 0x07, u16::from(crc));
    put32(&mut w, 0x08, id.vendor);
    put32(&mut w, 0x0A, id.product);
    put32(&mut w, 0x0C, id.revision);
    put32(&mut w, 0x0E, id.serial);
    put16(&mut w, 0x18, MBX_OUT);
    put16(&mut w, 0x19, MBX_LEN);
    put16(&mut w, 0x1A, MBX_IN);
    put16(&mut w, 0x1B, MBX_LEN);
    put16(&mut w, 0x1C, 0x0004); // mailbox protocols: CoE
    put16(&mut w, 0x3E, 0x000F); // EEPROM size: 16 kbit, stated as kbit − 1
    put16(&mut w, 0x3F, 0x0001); // SII version

    let mut strings_body = vec![strings.len() as u8];
    for s in &strings {
        strings_body.push(s.len() as u8);
        strings_body.extend_from_slice(s.as_bytes());
    }
    category(&mut w, 10, strings_body);

    let mut general = vec![0u8; 32];
    general[0] = 2; // group string
    general[1] = 0; // no image
    general[2] = 3; // order string
    general[3] = 1; // name string
    general[5] = 0x01 | 0x04 | 0x08; // CoE: SDO, PDO assign, PDO configuration
    general[11] = 0x01; // flags: SAFE-OP enabled
    general[14..16].copy_from_slice(&0x0011u16.to_le_bytes()); // ports 0 and 1: MII
    category(&mut w, 30, general);

    // FMMU usage: outputs, inputs, sync manager status
    category(&mut w, 40, vec![1, 2, 3, 0]);

    let mut smb = Vec::new();
    for s in sms {
        smb.extend_from_slice(&s.start.to_le_bytes());
        smb.extend_from_slice(&s.len.to_le_bytes());
        smb.push(s.control);
        smb.push(0);
        smb.push(if s.len > 0 || s.kind >= 3 { 1 } else { 0 });
        smb.push(s.kind);
    }
    category(&mut w, 41, smb);
    for (kind, body) in pdo_bodies {
        if !body.is_empty() {
            category(&mut w, kind, body);
        }
    }
    w.extend_from_slice(&0xFFFFu16.to_le_bytes());
    w.resize(2048, 0xFF);
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_starts_with_identity_and_walks_to_its_end_marker() {
        let id = Identity {
            vendor: 0xDEAD_BEEF,
            product: 0x1234,
            revision: 7,
            serial: 9,
            name: "unit",
            order: "U-1",
            group: "test",
        };
        let img = image(&id, &[], &[], &[]);
        assert_eq!(
            u32::from_le_bytes(img[16..20].try_into().unwrap()),
            0xDEAD_BEEF
        );
        let mut at = 0x80;
        let mut kinds = Vec::new();
        loop {
            let kind = u16::from_le_bytes([img[at], img[at + 1]]);
            if kind == 0xFFFF {
                break;
            }
            kinds.push(kind);
            let words = u16::from_le_bytes([img[at + 2], img[at + 3]]) as usize;
            at += 4 + 2 * words;
        }
        assert_eq!(kinds, vec![10, 30, 40, 41]);
    }
}
