/// What can go wrong on a Dynamixel bus, as a controller sees it. Each names the port
/// (the device path, or `emulated`) and, where there is one, the servo ID.
#[derive(Debug, thiserror::Error)]
pub enum DynamixelError {
    #[error("{port}: cannot open: {message}")]
    Open { port: String, message: String },
    #[error("{port}: {message}")]
    Io { port: String, message: String },
    #[error("{port}: ID {id}: no status within {timeout_ms} ms ({attempts} attempts)")]
    Timeout { port: String, id: u8, timeout_ms: u64, attempts: u32 },
    #[error("{port}: ID {id}: status with error 0x{error:02X} ({})", describe(*error))]
    Status { port: String, id: u8, error: u8 },
    #[error("{port}: ID {id}: {message}")]
    Reply { port: String, id: u8, message: String },
    #[error("{port}: {message}")]
    Request { port: String, message: String },
}

/// The Protocol 2.0 status error codes (e-Manual, "Status Packet").
fn describe(error: u8) -> &'static str {
    match error & 0x7F {
        0 if error & 0x80 != 0 => "alert: hardware error status set",
        1 => "result fail",
        2 => "instruction error",
        3 => "CRC error",
        4 => "data range error",
        5 => "data length error",
        6 => "data limit error",
        7 => "access error",
        _ => "unknown error",
    }
}
