//! The CoE object dictionary of an emulated SubDevice and its SDO server (ETG.1000.6 §5.6):
//! expedited and normal upload and download, with the CANopen abort codes a MainDevice
//! expects when it asks for something that is not there or not allowed.

pub const ABORT_TOGGLE: u32 = 0x0503_0000;
pub const ABORT_COMMAND: u32 = 0x0504_0001;
pub const ABORT_READ_ONLY: u32 = 0x0601_0002;
pub const ABORT_NO_OBJECT: u32 = 0x0602_0000;
pub const ABORT_LENGTH: u32 = 0x0607_0010;
pub const ABORT_LENGTH_HIGH: u32 = 0x0607_0012;
pub const ABORT_LENGTH_LOW: u32 = 0x0607_0013;
pub const ABORT_CANNOT_MAP: u32 = 0x0604_0041;
pub const ABORT_VALUE_RANGE: u32 = 0x0609_0030;
pub const ABORT_NO_SUBINDEX: u32 = 0x0609_0011;
pub const ABORT_STATE: u32 = 0x0800_0022;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    ReadOnly,
    ReadWrite,
    /// Writable in PRE-OP only (PDO mapping and assignment).
    PreOp,
}

#[derive(Clone, Debug)]
pub struct Entry {
    pub index: u16,
    pub sub: u8,
    pub value: Vec<u8>,
    pub access: Access,
    /// May be mapped into a PDO.
    pub mappable: bool,
}

/// Entries kept sorted by (index, subindex), so lookups are a binary search.
#[derive(Clone, Debug, Default)]
pub struct Dictionary {
    entries: Vec<Entry>,
}

impl Dictionary {
    pub fn insert(&mut self, index: u16, sub: u8, value: &[u8], access: Access, mappable: bool) {
        let e = Entry {
            index,
            sub,
            value: value.to_vec(),
            access,
            mappable,
        };
        match self.position(index, sub) {
            Ok(i) => self.entries[i] = e,
            Err(i) => self.entries.insert(i, e),
        }
    }

    fn position(&self, index: u16, sub: u8) -> Result<usize, usize> {
        self.entries
            .binary_search_by(|e| (e.index, e.sub).cmp(&(index, sub)))
    }

    pub fn slot(&self, index: u16, sub: u8) -> Option<usize> {
        self.position(index, sub).ok()
    }

    pub fn entry(&self, slot: usize) -> &Entry {
        &self.entries[slot]
    }

    pub fn value(&self, slot: usize) -> &[u8] {
        &self.entries[slot].value
    }

    pub fn value_mut(&mut self, slot: usize) -> &mut [u8] {
        &mut self.entries[slot].value
    }

    pub fn has_object(&self, index: u16) -> bool {
        let i = self.entries.partition_point(|e| e.index < index);
        self.entries.get(i).is_some_and(|e| e.index == index)
    }

    pub fn get(&self, index: u16, sub: u8) -> Option<&[u8]> {
        self.slot(index, sub).map(|s| self.value(s))
    }

    pub fn u32(&self, index: u16, sub: u8) -> Option<u32> {
        let v = self.get(index, sub)?;
        let mut b = [0u8; 4];
        b[..v.len().min(4)].copy_from_slice(&v[..v.len().min(4)]);
        Some(u32::from_le_bytes(b))
    }

    pub fn set_u32(&mut self, index: u16, sub: u8, v: u32) {
        if let Some(s) = self.slot(index, sub) {
            let n = self.entries[s].value.len().min(4);
            self.entries[s].value[..n].copy_from_slice(&v.to_le_bytes()[..n]);
        }
    }

    /// A read as an SDO client sees it.
    pub fn upload(&self, index: u16, sub: u8) -> Result<&[u8], u32> {
        match self.slot(index, sub) {
            Some(s) => Ok(self.value(s)),
            None if self.has_object(index) => Err(ABORT_NO_SUBINDEX),
            None => Err(ABORT_NO_OBJECT),
        }
    }

    /// A write as an SDO client makes it, as strictly as a real device takes it. `preop` says
    /// whether the ESC is in PRE-OP, where mapping objects may change. The data must be the
    /// entry's size (CiA 301's "too high" or "too low" otherwise); a PDO mapping entry must
    /// name an object that exists, may be mapped and has the size it states; an assignment
    /// entry must name a PDO that exists; a mode of operation (0x6060) must be one the
    /// device lists in 0x6502.
    pub fn download(&mut self, index: u16, sub: u8, data: &[u8], preop: bool) -> Result<(), u32> {
        let Some(s) = self.slot(index, sub) else {
            return Err(if self.has_object(index) {
                ABORT_NO_SUBINDEX
            } else {
                ABORT_NO_OBJECT
            });
        };
        let e = &self.entries[s];
        match e.access {
            Access::ReadOnly => return Err(ABORT_READ_ONLY),
            Access::PreOp if !preop => return Err(ABORT_STATE),
            _ => {}
        }
        match data.len().cmp(&e.value.len()) {
            std::cmp::Ordering::Greater => return Err(ABORT_LENGTH_HIGH),
            std::cmp::Ordering::Less => return Err(ABORT_LENGTH_LOW),
            std::cmp::Ordering::Equal => {}
        }
        let word = |n: usize| {
            let mut b = [0u8; 4];
            b[..n].copy_from_slice(&data[..n]);
            u32::from_le_bytes(b)
        };
        let pdo_mapping = matches!(index, 0x1600..=0x17FF | 0x1A00..=0x1BFF);
        if pdo_mapping && sub >= 1 && data.len() == 4 {
            let m = word(4);
            let (object, osub, bits) = ((m >> 16) as u16, (m >> 8) as u8, (m & 0xFF) as usize);
            let mappable = self.slot(object, osub).is_some_and(|t| {
                self.entries[t].mappable && self.entries[t].value.len() * 8 == bits
            });
            if object != 0 && !mappable {
                return Err(ABORT_CANNOT_MAP);
            }
        }
        let assignment = matches!(index, 0x1C12 | 0x1C13);
        if assignment && sub >= 1 && data.len() == 2 {
            let pdo = word(2) as u16;
            if pdo != 0 && !self.has_object(pdo) {
                return Err(ABORT_VALUE_RANGE);
            }
        }
        // a mode of operation the drive does not list in 0x6502 is out of its value range
        if index == 0x6060 && sub == 0 && data.len() == 1 {
            let mode = data[0] as i8;
            let listed = self.u32(0x6502, 0).unwrap_or(u32::MAX);
            if mode != 0 && !(1..=32).contains(&mode) || mode > 0 && listed & (1 << (mode - 1)) == 0
            {
                return Err(ABORT_VALUE_RANGE);
            }
        }
        let e = &mut self.entries[s];
        e.value.copy_from_slice(data);
        Ok(())
    }
}

/// Answer one CoE mailbox payload (after the 6-byte mailbox header). Returns the response
/// payload length written into `out`, or `None` for a CoE service this server does not give.
/// Every object here fits one mailbox, so no transfer is segmented.
pub fn serve(dict: &mut Dictionary, preop: bool, req: &[u8], out: &mut [u8]) -> Option<usize> {
    if req.len() < 10 {
        return None;
    }
    let service = u16::from_le_bytes([req[0], req[1]]) >> 12;
    if service != 2 {
        return None; // only SDO requests
    }
    let cmd = req[2];
    let index = u16::from_le_bytes([req[3], req[4]]);
    let sub = req[5];
    let abort = |out: &mut [u8], code: u32| {
        out[0..2].copy_from_slice(&(2u16 << 12).to_le_bytes());
        out[2] = 0x80;
        out[3..5].copy_from_slice(&index.to_le_bytes());
        out[5] = sub;
        out[6..10].copy_from_slice(&code.to_le_bytes());
        Some(10)
    };
    if cmd & 0x10 != 0 {
        return abort(out, ABORT_COMMAND); // complete access is not offered (SII CoE details)
    }
    let respond_header = |out: &mut [u8], c: u8| {
        out[0..2].copy_from_slice(&(3u16 << 12).to_le_bytes());
        out[2] = c;
        out[3..5].copy_from_slice(&index.to_le_bytes());
        out[5] = sub;
    };
    match cmd >> 5 {
        // initiate upload
        2 => match dict.upload(index, sub) {
            Err(code) => abort(out, code),
            Ok(v) if v.len() <= 4 => {
                respond_header(out, 0x43 | (((4 - v.len()) as u8) << 2));
                out[6..10].fill(0);
                out[6..6 + v.len()].copy_from_slice(v);
                Some(10)
            }
            Ok(v) => {
                if 10 + v.len() > out.len() {
                    return abort(out, ABORT_LENGTH);
                }
                respond_header(out, 0x41);
                out[6..10].copy_from_slice(&(v.len() as u32).to_le_bytes());
                out[10..10 + v.len()].copy_from_slice(v);
                Some(10 + v.len())
            }
        },
        // initiate download
        1 => {
            let expedited = cmd & 0x02 != 0;
            let data: &[u8] = if expedited {
                // "size not indicated": the entry's own size, as a device knows it
                let n = if cmd & 0x01 != 0 {
                    4 - usize::from((cmd >> 2) & 0x03)
                } else {
                    dict.get(index, sub).map_or(4, |v| v.len().min(4))
                };
                &req[6..6 + n]
            } else {
                let n = u32::from_le_bytes([req[6], req[7], req[8], req[9]]) as usize;
                if req.len() < 10 + n {
                    return abort(out, ABORT_TOGGLE);
                }
                &req[10..10 + n]
            };
            match dict.download(index, sub, data, preop) {
                Err(code) => abort(out, code),
                Ok(()) => {
                    respond_header(out, 0x60);
                    out[6..10].fill(0);
                    Some(10)
                }
            }
        }
        _ => abort(out, ABORT_COMMAND),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dict() -> Dictionary {
        let mut d = Dictionary::default();
        d.insert(
            0x1000,
            0,
            &0x0002_0192u32.to_le_bytes(),
            Access::ReadOnly,
            false,
        );
        d.insert(0x1008, 0, b"vivrig emulated drive", Access::ReadOnly, false);
        d.insert(0x6060, 0, &[0], Access::ReadWrite, true);
        d.insert(0x1C12, 0, &[1], Access::PreOp, false);
        d
    }

    fn request(cmd: u8, index: u16, sub: u8, data: &[u8]) -> Vec<u8> {
        let mut r = (2u16 << 12).to_le_bytes().to_vec();
        r.push(cmd);
        r.extend_from_slice(&index.to_le_bytes());
        r.push(sub);
        r.extend_from_slice(data);
        r.resize(10.max(r.len()), 0);
        r
    }

    #[test]
    fn expedited_and_normal_uploads_carry_the_value_and_its_size() {
        let mut d = dict();
        let mut out = [0u8; 122];
        let n = serve(&mut d, true, &request(0x40, 0x1000, 0, &[]), &mut out).unwrap();
        assert_eq!((n, out[2]), (10, 0x43));
        assert_eq!(
            u32::from_le_bytes(out[6..10].try_into().unwrap()),
            0x0002_0192
        );
        let n = serve(&mut d, true, &request(0x40, 0x6060, 0, &[]), &mut out).unwrap();
        assert_eq!((n, out[2]), (10, 0x4F)); // one byte: size bits say 3 unused
        let n = serve(&mut d, true, &request(0x40, 0x1008, 0, &[]), &mut out).unwrap();
        assert_eq!(out[2], 0x41);
        assert_eq!(&out[10..n], b"vivrig emulated drive");
    }

    #[test]
    fn downloads_follow_access_rights_and_missing_objects_abort_with_their_codes() {
        let mut d = dict();
        let mut out = [0u8; 122];
        serve(&mut d, false, &request(0x2F, 0x6060, 0, &[9]), &mut out).unwrap();
        assert_eq!(out[2], 0x60);
        assert_eq!(d.get(0x6060, 0), Some(&[9u8][..]));
        let code = |out: &[u8]| u32::from_le_bytes(out[6..10].try_into().unwrap());
        serve(&mut d, false, &request(0x2F, 0x1C12, 0, &[0]), &mut out).unwrap();
        assert_eq!((out[2], code(&out)), (0x80, ABORT_STATE));
        serve(&mut d, true, &request(0x2F, 0x1C12, 0, &[0]), &mut out).unwrap();
        assert_eq!(out[2], 0x60);
        serve(
            &mut d,
            true,
            &request(0x23, 0x1000, 0, &[1, 2, 3, 4]),
            &mut out,
        )
        .unwrap();
        assert_eq!(code(&out), ABORT_READ_ONLY);
        serve(&mut d, true, &request(0x40, 0x2000, 0, &[]), &mut out).unwrap();
        assert_eq!(code(&out), ABORT_NO_OBJECT);
        serve(&mut d, true, &request(0x40, 0x1000, 3, &[]), &mut out).unwrap();
        assert_eq!(code(&out), ABORT_NO_SUBINDEX);
        serve(
            &mut d,
            true,
            &request(0x23, 0x6060, 0, &[1, 2, 3, 4]),
            &mut out,
        )
        .unwrap();
        assert_eq!(code(&out), ABORT_LENGTH_HIGH);
    }

    #[test]
    fn a_write_of_the_wrong_size_or_a_mapping_of_what_cannot_be_mapped_is_refused() {
        let mut d = dict();
        d.insert(0x607F, 0, &0u32.to_le_bytes(), Access::ReadWrite, false);
        d.insert(0x6041, 0, &0u16.to_le_bytes(), Access::ReadOnly, true);
        d.insert(0x1A00, 0, &[0], Access::PreOp, false);
        d.insert(0x1A00, 1, &0u32.to_le_bytes(), Access::PreOp, false);
        d.insert(0x1C13, 0, &[0], Access::PreOp, false);
        d.insert(0x1C13, 1, &0u16.to_le_bytes(), Access::PreOp, false);
        let mut out = [0u8; 122];
        let code = |out: &[u8]| u32::from_le_bytes(out[6..10].try_into().unwrap());
        // two bytes into a u32: too low, as a real drive answers; four "size not indicated"
        // bytes into the same u32 are its size
        serve(&mut d, true, &request(0x2B, 0x607F, 0, &[1, 0]), &mut out).unwrap();
        assert_eq!(code(&out), ABORT_LENGTH_LOW);
        serve(
            &mut d,
            true,
            &request(0x22, 0x607F, 0, &[1, 2, 3, 4]),
            &mut out,
        )
        .unwrap();
        assert_eq!((out[2], d.u32(0x607F, 0)), (0x60, Some(0x0403_0201)));
        let map = |o: u32| o.to_le_bytes();
        // the statusword maps at its 16 bits; at 32, or an absent or unmappable object, not
        for (entry, want) in [
            (0x6041_0010u32, 0x60),
            (0x6041_0020, 0x80),
            (0x6064_0020, 0x80),
            (0x607F_0020, 0x80),
        ] {
            serve(
                &mut d,
                true,
                &request(0x23, 0x1A00, 1, &map(entry)),
                &mut out,
            )
            .unwrap();
            assert_eq!(out[2], want, "{entry:#010x}");
            if want == 0x80 {
                assert_eq!(code(&out), ABORT_CANNOT_MAP);
            }
        }
        serve(
            &mut d,
            true,
            &request(0x2B, 0x1C13, 1, &0x1A00u16.to_le_bytes()),
            &mut out,
        )
        .unwrap();
        assert_eq!(out[2], 0x60);
        serve(
            &mut d,
            true,
            &request(0x2B, 0x1C13, 1, &0x1A05u16.to_le_bytes()),
            &mut out,
        )
        .unwrap();
        assert_eq!(code(&out), ABORT_VALUE_RANGE);
    }
}
