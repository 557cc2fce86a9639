//! The EtherCAT frame as it crosses the wire (ETG.1000.4): an Ethernet frame of EtherType
//! 0x88A4 holding a two-byte header and a chain of datagrams, each with a command, an
//! address, its data and a working counter that every SubDevice it reaches may increment.

pub const ETHERTYPE: u16 = 0x88A4;
pub const ETH_HEADER: usize = 14;
/// Datagram header: command, index, address (4), length and flags (2), IRQ (2).
pub const DG_HEADER: usize = 10;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    Nop,
    Aprd,
    Apwr,
    Aprw,
    Fprd,
    Fpwr,
    Fprw,
    Brd,
    Bwr,
    Brw,
    Lrd,
    Lwr,
    Lrw,
    Armw,
    Frmw,
}

impl Command {
    pub fn from_code(code: u8) -> Option<Self> {
        use Command::*;
        Some(match code {
            0 => Nop,
            1 => Aprd,
            2 => Apwr,
            3 => Aprw,
            4 => Fprd,
            5 => Fpwr,
            6 => Fprw,
            7 => Brd,
            8 => Bwr,
            9 => Brw,
            10 => Lrd,
            11 => Lwr,
            12 => Lrw,
            13 => Armw,
            14 => Frmw,
            _ => return None,
        })
    }
}

/// Where each datagram of an EtherCAT frame lies in the buffer: (start of its header, data
/// length). `None` if the frame is not EtherCAT or is malformed (a real ESC drops such a
/// frame's processing and forwards it unchanged; so does the emulator).
pub fn datagrams(frame: &[u8], out: &mut Vec<(usize, usize)>) -> Option<()> {
    out.clear();
    if frame.len() < ETH_HEADER + 2 || u16::from_be_bytes([frame[12], frame[13]]) != ETHERTYPE {
        return None;
    }
    let header = u16::from_le_bytes([frame[14], frame[15]]);
    let (len, kind) = (usize::from(header & 0x07FF), header >> 12);
    if kind != 1 || ETH_HEADER + 2 + len > frame.len() {
        return None;
    }
    let end = ETH_HEADER + 2 + len;
    let mut at = ETH_HEADER + 2;
    loop {
        if at + DG_HEADER + 2 > end {
            return None;
        }
        let lf = u16::from_le_bytes([frame[at + 6], frame[at + 7]]);
        let dlen = usize::from(lf & 0x07FF);
        if at + DG_HEADER + dlen + 2 > end {
            return None;
        }
        out.push((at, dlen));
        at += DG_HEADER + dlen + 2;
        if lf & 0x8000 == 0 {
            return Some(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(dgs: &[(u8, &[u8])]) -> Vec<u8> {
        let mut f = vec![0xff; 12];
        f.extend_from_slice(&ETHERTYPE.to_be_bytes());
        let body: usize = dgs.iter().map(|(_, d)| DG_HEADER + d.len() + 2).sum();
        f.extend_from_slice(&((body as u16) | 0x1000).to_le_bytes());
        for (i, (cmd, d)) in dgs.iter().enumerate() {
            let more = if i + 1 < dgs.len() { 0x8000 } else { 0 };
            f.extend_from_slice(&[*cmd, i as u8, 0, 0, 0, 0]);
            f.extend_from_slice(&((d.len() as u16) | more).to_le_bytes());
            f.extend_from_slice(&[0, 0]);
            f.extend_from_slice(d);
            f.extend_from_slice(&[0, 0]);
        }
        f
    }

    #[test]
    fn a_chain_of_datagrams_is_found_and_a_short_one_is_refused() {
        let f = frame(&[(7, &[0, 0]), (4, &[0; 6])]);
        let mut v = Vec::new();
        datagrams(&f, &mut v).unwrap();
        assert_eq!(v, vec![(16, 2), (30, 6)]);
        assert!(datagrams(&f[..f.len() - 1], &mut v).is_none());
        let mut ip = f.clone();
        ip[12] = 0x08;
        ip[13] = 0x00;
        assert!(datagrams(&ip, &mut v).is_none());
    }
}
