//! Packets as hexadecimal text, as the SDK vectors and the tests write them.

/// `[0xff, 0x0d]` → `"ff0d"`.
pub fn encode(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `"ff0d"` → `[0xff, 0x0d]`; `None` if the text has an odd length or a non-hex digit.
pub fn decode(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len()).step_by(2).map(|i| text.get(i..i + 2).and_then(|d| u8::from_str_radix(d, 16).ok())).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trips_and_rejects_bad_text() {
        let bytes = [0xff, 0xff, 0xfd, 0x00, 0x01, 0x0a];
        assert_eq!(super::encode(&bytes), "fffffd00010a");
        assert_eq!(super::decode("fffffd00010a").unwrap(), bytes);
        assert_eq!(super::decode("FFfd").unwrap(), [0xff, 0xfd]);
        assert!(super::decode("fff").is_none() && super::decode("zz").is_none() && super::decode("é0").is_none());
    }
}
