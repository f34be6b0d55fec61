//! How a `.t3d` recognises the OBJ it was made from: a [`SourceStamp`] (size and modification
//! time, checked without reading the file) and, when the stamp does not match, the
//! [`source_hash`] of the bytes (XXH3, 64 bit: stable across builds and platforms, and fast
//! enough that re-checking a 60 MB OBJ costs a few milliseconds).

use std::time::{Duration, SystemTime};

/// Hashes the bytes of a source file (XXH3-64, seed 0).
pub fn source_hash(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// The size and modification time of a source file, as recorded in a `.t3d`.
///
/// Written by the `.t3d` writers (the OBJ cache and `obj2t3d`) from the OBJ's metadata taken
/// *before* its bytes were read; read by [`super::load_obj_cached`], which trusts a cache whose
/// stamp equals the OBJ's current one without reading the OBJ. `modified_ns == 0` means "not
/// recorded": such a cache is always checked by hash.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceStamp {
    /// The source's length in bytes.
    pub size: u64,
    /// The source's modification time in nanoseconds since the Unix epoch; 0 if unknown.
    pub modified_ns: u64,
}

impl SourceStamp {
    /// No stamp: the cache is always verified by hash.
    pub const UNKNOWN: SourceStamp = SourceStamp {
        size: 0,
        modified_ns: 0,
    };

    /// How long after its last modification a file's stamp is trusted. File systems store
    /// modification times in ticks (a few milliseconds on Linux, two seconds on FAT), so a file
    /// rewritten with the same size within one tick of the stamp would keep it; a stamp is only
    /// recorded once the file has been left alone for longer than any tick.
    pub const SETTLE_TIME: Duration = Duration::from_secs(2);

    /// The stamp of a file with metadata `meta`, taken at `now`. [`SourceStamp::UNKNOWN`] when
    /// the modification time is unavailable, before the epoch, or less than
    /// [`SourceStamp::SETTLE_TIME`] before `now` (or in the future).
    pub fn from_metadata(meta: &std::fs::Metadata, now: SystemTime) -> SourceStamp {
        let Ok(modified) = meta.modified() else {
            return SourceStamp::UNKNOWN;
        };
        let settled = now
            .duration_since(modified)
            .is_ok_and(|age| age >= Self::SETTLE_TIME);
        let ns = modified
            .duration_since(SystemTime::UNIX_EPOCH)
            .ok()
            .and_then(|d| u64::try_from(d.as_nanos()).ok())
            .filter(|&ns| ns != 0);
        match ns {
            Some(modified_ns) if settled => SourceStamp {
                size: meta.len(),
                modified_ns,
            },
            _ => SourceStamp::UNKNOWN,
        }
    }

    /// Whether a stamp was recorded (a cache without one is checked by hash).
    pub fn is_known(&self) -> bool {
        self.modified_ns != 0
    }

    /// Whether `self` (recorded in a cache) proves that the file now stamped `current` is
    /// unchanged: both known and equal.
    pub fn matches(&self, current: &SourceStamp) -> bool {
        self.is_known() && self == current
    }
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

    #[test]
    fn hash_is_xxh3_64_as_documented() {
        // The XXH3-64 (seed 0) value of the empty input, from the reference implementation.
        assert_eq!(source_hash(b""), 0x2d06_8005_38d3_94c2);
    }

    #[test]
    fn a_fresh_file_gets_no_stamp_and_a_settled_one_does() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.obj");
        std::fs::write(&f, b"v 0 0 0\n").unwrap();
        let meta = std::fs::metadata(&f).unwrap();
        let modified = meta.modified().unwrap();
        assert_eq!(
            SourceStamp::from_metadata(&meta, modified + Duration::from_millis(10)),
            SourceStamp::UNKNOWN,
            "a file modified 10 ms ago may still change within the same tick"
        );
        let later = SourceStamp::from_metadata(&meta, modified + Duration::from_secs(3));
        assert!(later.is_known(), "{later:?}");
        assert_eq!(later.size, 8);
        assert!(later.matches(&later));
        assert!(!SourceStamp::UNKNOWN.matches(&SourceStamp::UNKNOWN));
    }
}
