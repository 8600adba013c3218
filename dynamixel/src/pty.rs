//! A bus on a pseudo-terminal: outside clients (the ROBOTIS SDK, a user's robot code)
//! open the printed device path as if it were a USB-RS485 adapter.

use std::ffi::CStr;
use std::io;

/// The master side of a pty in raw mode; the slave path is what clients open.
pub struct Pty {
    master: libc::c_int,
    /// Kept open so the master never sees a hang-up between client sessions.
    slave: libc::c_int,
    pub path: String,
}

fn check(r: libc::c_int, what: &str) -> io::Result<libc::c_int> {
    if r < 0 {
        Err(io::Error::new(io::Error::last_os_error().kind(), format!("{what}: {}", io::Error::last_os_error())))
    } else {
        Ok(r)
    }
}

impl Pty {
    pub fn open() -> io::Result<Self> {
        // SAFETY: plain libc calls on descriptors this function owns; buffers are sized.
        unsafe {
            let master = check(libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY), "posix_openpt")?;
            check(libc::grantpt(master), "grantpt")?;
            check(libc::unlockpt(master), "unlockpt")?;
            let mut buf = [0 as libc::c_char; 128];
            check(libc::ptsname_r(master, buf.as_mut_ptr(), buf.len()), "ptsname_r")?;
            let path = CStr::from_ptr(buf.as_ptr()).to_string_lossy().into_owned();
            let slave = check(libc::open(buf.as_ptr(), libc::O_RDWR | libc::O_NOCTTY), "open slave")?;
            let mut tio: libc::termios = std::mem::zeroed();
            check(libc::tcgetattr(slave, &mut tio), "tcgetattr")?;
            libc::cfmakeraw(&mut tio);
            check(libc::tcsetattr(slave, libc::TCSANOW, &tio), "tcsetattr")?;
            let flags = check(libc::fcntl(master, libc::F_GETFL), "fcntl")?;
            check(libc::fcntl(master, libc::F_SETFL, flags | libc::O_NONBLOCK), "fcntl")?;
            Ok(Pty { master, slave, path })
        }
    }

    /// Bytes the client has written since the last call (never blocks).
    pub fn read_available(&mut self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut buf = [0u8; 4096];
        loop {
            // SAFETY: reading into a local buffer of the given size.
            let n = unsafe { libc::read(self.master, buf.as_mut_ptr().cast(), buf.len()) };
            if n <= 0 {
                return out;
            }
            out.extend_from_slice(&buf[..n as usize]);
        }
    }

    /// Sends bytes to the client.
    pub fn write_all(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            // SAFETY: writing from a live slice.
            let n = unsafe { libc::write(self.master, bytes.as_ptr().cast(), bytes.len()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                if e.kind() == io::ErrorKind::WouldBlock {
                    std::thread::sleep(std::time::Duration::from_micros(100));
                    continue;
                }
                return Err(e);
            }
            bytes = &bytes[n as usize..];
        }
        Ok(())
    }
}

impl Pty {
    /// Sends what the client's buffer takes now, dropping the rest (a sensor streaming to
    /// a port nobody reads); returns the bytes sent.
    pub fn write_some(&mut self, bytes: &[u8]) -> io::Result<usize> {
        // SAFETY: writing from a live slice.
        let n = unsafe { libc::write(self.master, bytes.as_ptr().cast(), bytes.len()) };
        if n < 0 {
            let e = io::Error::last_os_error();
            return if e.kind() == io::ErrorKind::WouldBlock { Ok(0) } else { Err(e) };
        }
        Ok(n as usize)
    }
}

impl Drop for Pty {
    fn drop(&mut self) {
        // SAFETY: closing descriptors this value owns.
        unsafe {
            libc::close(self.slave);
            libc::close(self.master);
        }
    }
}
