//! A Linux AF_PACKET socket bound to one interface for EtherType 0x88A4: how the emulated
//! SubDevices sit on the wire. (The MainDevice side uses ethercrab's own socket.)

use std::io;

use crate::wire::ETHERTYPE;

pub struct RawSocket {
    fd: libc::c_int,
}

fn os_error(what: &str, iface: &str) -> String {
    let e = io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EPERM) | Some(libc::EACCES) => format!(
            "{what} on {iface}: permission denied; raw sockets need root or CAP_NET_RAW \
             (setcap cap_net_raw,cap_net_admin+ep on the Python interpreter)"
        ),
        Some(libc::ENODEV) => format!("{what}: there is no network interface named {iface:?}"),
        _ => format!("{what} on {iface}: {e}"),
    }
}

impl RawSocket {
    pub fn open(iface: &str) -> Result<Self, String> {
        let name = std::ffi::CString::new(iface)
            .map_err(|_| format!("interface name {iface:?} holds a NUL"))?;
        // SAFETY: plain libc calls on a C string we own; the fd is checked before use.
        unsafe {
            let index = libc::if_nametoindex(name.as_ptr());
            if index == 0 {
                return Err(format!("there is no network interface named {iface:?}"));
            }
            let proto = (ETHERTYPE).to_be() as libc::c_int;
            let fd = libc::socket(libc::AF_PACKET, libc::SOCK_RAW, proto);
            if fd < 0 {
                return Err(os_error("opening a raw socket", iface));
            }
            let mut addr: libc::sockaddr_ll = std::mem::zeroed();
            addr.sll_family = libc::AF_PACKET as u16;
            addr.sll_protocol = ETHERTYPE.to_be();
            addr.sll_ifindex = index as i32;
            let r = libc::bind(
                fd,
                &addr as *const libc::sockaddr_ll as *const libc::sockaddr,
                std::mem::size_of::<libc::sockaddr_ll>() as u32,
            );
            if r < 0 {
                let e = os_error("binding the raw socket", iface);
                libc::close(fd);
                return Err(e);
            }
            // our own replies must not come back to us as frames from a MainDevice
            let one: libc::c_int = 1;
            libc::setsockopt(
                fd,
                libc::SOL_PACKET,
                libc::PACKET_IGNORE_OUTGOING,
                &one as *const libc::c_int as *const libc::c_void,
                std::mem::size_of::<libc::c_int>() as u32,
            );
            Ok(RawSocket { fd })
        }
    }

    /// Wait up to `timeout_ms` for a frame; its length, or `None` on timeout.
    pub fn recv(&self, buf: &mut [u8], timeout_ms: i32) -> io::Result<Option<usize>> {
        let mut p = libc::pollfd {
            fd: self.fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one pollfd we own; recv into a buffer of the stated length.
        unsafe {
            let r = libc::poll(&mut p, 1, timeout_ms);
            if r < 0 {
                let e = io::Error::last_os_error();
                return if e.kind() == io::ErrorKind::Interrupted {
                    Ok(None)
                } else {
                    Err(e)
                };
            }
            if r == 0 {
                return Ok(None);
            }
            if p.revents & (libc::POLLERR | libc::POLLHUP | libc::POLLNVAL) != 0
                && p.revents & libc::POLLIN == 0
            {
                return Err(io::Error::other("the interface went away"));
            }
            let n = libc::recv(self.fd, buf.as_mut_ptr() as *mut libc::c_void, buf.len(), 0);
            if n < 0 {
                let e = io::Error::last_os_error();
                return match e.raw_os_error() {
                    // a link going down reports ENETDOWN once; the caller keeps waiting
                    Some(libc::ENETDOWN) | Some(libc::EINTR) | Some(libc::EAGAIN) => Ok(None),
                    _ => Err(e),
                };
            }
            Ok(Some(n as usize))
        }
    }

    pub fn send(&self, buf: &[u8]) -> io::Result<()> {
        // SAFETY: send from a buffer of the stated length on our socket.
        let n = unsafe { libc::send(self.fd, buf.as_ptr() as *const libc::c_void, buf.len(), 0) };
        if n < 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(())
    }
}

impl Drop for RawSocket {
    fn drop(&mut self) {
        // SAFETY: closing the fd this value owns, once.
        unsafe {
            libc::close(self.fd);
        }
    }
}
