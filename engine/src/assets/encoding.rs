//! Turning the bytes of a text asset (OBJ, MTL) into a `String`: UTF-8 BOM stripped, UTF-16
//! rejected, invalid UTF-8 decoded as Latin-1, CR-only line endings normalised.

use std::borrow::Cow;

/// The text of a file and what had to be repaired to get it.
#[derive(Debug)]
pub(crate) struct DecodedText {
    pub text: String,
    /// Human-readable repairs, e.g. "decoded as Latin-1 (first invalid byte on line 3)".
    pub repairs: Vec<String>,
}

/// Why the bytes cannot be text.
#[derive(Debug, PartialEq)]
pub(crate) enum DecodeError {
    Utf16,
}

/// Decodes the bytes of an OBJ or MTL file.
pub(crate) fn decode_text(bytes: &[u8]) -> Result<DecodedText, DecodeError> {
    let mut repairs = Vec::new();
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(DecodeError::Utf16);
    }
    // UTF-16 without a BOM: ASCII text has a zero byte every other byte.
    let probe = &bytes[..bytes.len().min(256)];
    let zeros = probe.iter().filter(|&&b| b == 0).count();
    if probe.len() >= 4 && zeros * 3 >= probe.len() {
        return Err(DecodeError::Utf16);
    }
    let mut body = bytes;
    if let Some(rest) = body.strip_prefix(&[0xEF, 0xBB, 0xBF]) {
        body = rest;
        repairs.push("UTF-8 byte-order mark stripped".to_owned());
    }
    let text: Cow<'_, str> = match std::str::from_utf8(body) {
        Ok(s) => Cow::Borrowed(s),
        Err(e) => {
            let offset = e.valid_up_to();
            let line = 1 + body
                .get(..offset)
                .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
            repairs.push(format!(
                "not UTF-8 (first invalid byte on line {line}); decoded as Latin-1"
            ));
            Cow::Owned(body.iter().map(|&b| char::from(b)).collect())
        }
    };
    let text = if text.contains('\r') {
        let has_lone_cr = text
            .as_bytes()
            .windows(2)
            .any(|w| w[0] == b'\r' && w[1] != b'\n')
            || text.ends_with('\r');
        if has_lone_cr {
            repairs.push("CR-only line endings normalised".to_owned());
        }
        text.replace("\r\n", "\n").replace('\r', "\n")
    } else {
        text.into_owned()
    };
    Ok(DecodedText { text, repairs })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn bom_is_stripped_so_first_line_survives() {
        let d = decode_text(b"\xEF\xBB\xBFv 1 2 3\n").unwrap();
        assert_eq!(d.text, "v 1 2 3\n", "BOM must be removed");
    }

    #[test]
    fn latin1_is_decoded_lossily_and_reported() {
        let d = decode_text(b"o caf\xE9\nv 0 0 0\n").unwrap();
        assert!(d.text.starts_with("o café"), "got {:?}", d.text);
        assert!(d.repairs[0].contains("line 1"), "repair must name the line");
    }

    #[test]
    fn utf16_is_rejected() {
        assert_eq!(
            decode_text(b"\xFF\xFEv\0 \0").unwrap_err(),
            DecodeError::Utf16
        );
        assert_eq!(
            decode_text(b"v\0 \x001\0 \x002\0").unwrap_err(),
            DecodeError::Utf16
        );
    }

    #[test]
    fn cr_only_line_endings_become_newlines() {
        let d = decode_text(b"v 0 0 0\rv 1 0 0\r").unwrap();
        assert_eq!(d.text, "v 0 0 0\nv 1 0 0\n");
        assert_eq!(d.repairs.len(), 1, "CR-only must be reported");
        let crlf = decode_text(b"v 0 0 0\r\nv 1 0 0\r\n").unwrap();
        assert!(
            crlf.repairs.is_empty(),
            "CRLF is normal and needs no repair"
        );
    }
}
