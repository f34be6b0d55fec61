//! The source hash stored in `.t3d` files: 64-bit FNV-1a over the source bytes, stable across
//! builds and platforms.

/// Hashes the bytes of a source file (FNV-1a, 64 bit).
pub fn source_hash(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(PRIME);
    }
    // Mix in the length so that trailing zero bytes change the hash.
    h ^= bytes.len() as u64;
    h.wrapping_mul(PRIME)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn hash_changes_with_content_and_length() {
        assert_ne!(source_hash(b"v 0 0 0"), source_hash(b"v 0 0 1"));
        assert_ne!(source_hash(b""), source_hash(b"\0"));
        assert_eq!(
            source_hash(b"abc"),
            source_hash(b"abc"),
            "hash must be deterministic"
        );
    }
}
