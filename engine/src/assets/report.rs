//! The import report: every repair and omission the importer made, as structured warnings.

use std::fmt;

/// What kind of repair or omission a warning describes. The numeric codes are stored in `.t3d`
/// files and must not change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum WarningKind {
    /// Normals were missing and were generated (smooth within the crease angle).
    NormalsGenerated = 1,
    /// Texture coordinates were missing (set to zero; tangents are arbitrary there).
    UvsMissing = 2,
    /// A material was used but not defined, or its MTL file is missing or broken.
    MaterialMissing = 3,
    /// A texture file named by a material is missing or outside the asset root.
    TextureMissing = 4,
    /// Zero-length or non-finite normals were replaced by geometric ones.
    ZeroNormalsReplaced = 5,
    /// Triangles with zero area (kept; their normals and tangents are finite).
    DegenerateTriangles = 6,
    /// `l` polylines (or two-vertex faces) were skipped: they are never triangles.
    LinesSkipped = 7,
    /// `p` points (or one-vertex faces) were skipped.
    PointsSkipped = 8,
    /// The file was not valid UTF-8 and was decoded as Latin-1, or had a BOM or CR-only lines.
    EncodingRepaired = 9,
    /// Faces using non-finite positions were dropped; non-finite UVs were zeroed.
    NonFiniteDropped = 10,
    /// `usemtl` with an empty name: the default material is used.
    DefaultMaterial = 11,
    /// Some faces had texture coordinates or normals and others did not.
    MixedFaceFormats = 12,
    /// A texture could not be decoded; the fallback texture is used.
    TextureBroken = 13,
    /// A line the importer does not understand was ignored.
    Ignored = 14,
    /// A warning code this build does not know (read from a newer `.t3d`).
    Other = 0,
}

impl WarningKind {
    /// The stable numeric code stored in `.t3d` files.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The kind for a stored code; unknown codes become [`WarningKind::Other`].
    pub fn from_code(code: u32) -> Self {
        use WarningKind::*;
        [
            NormalsGenerated,
            UvsMissing,
            MaterialMissing,
            TextureMissing,
            ZeroNormalsReplaced,
            DegenerateTriangles,
            LinesSkipped,
            PointsSkipped,
            EncodingRepaired,
            NonFiniteDropped,
            DefaultMaterial,
            MixedFaceFormats,
            TextureBroken,
            Ignored,
        ]
        .into_iter()
        .find(|k| k.code() == code)
        .unwrap_or(Other)
    }

    /// Whether the warning is about the geometry (stored in the `.t3d` cache) rather than about
    /// materials and textures (which are re-read on every load).
    pub fn is_geometry(self) -> bool {
        !matches!(
            self,
            WarningKind::MaterialMissing
                | WarningKind::TextureMissing
                | WarningKind::TextureBroken
                | WarningKind::DefaultMaterial
        )
    }
}

/// One repair or omission, with a message that names the file (and line where it helps).
#[derive(Debug, Clone, PartialEq)]
pub struct ImportWarning {
    pub kind: WarningKind,
    pub message: String,
}

impl fmt::Display for ImportWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Everything the importer repaired or left out, returned with the mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportReport {
    pub warnings: Vec<ImportWarning>,
    /// True when the geometry came from an up-to-date `.t3d` cache instead of the OBJ.
    pub from_cache: bool,
}

impl ImportReport {
    /// Records a warning and logs it, once: an identical message is not added twice.
    pub fn warn(&mut self, kind: WarningKind, message: impl Into<String>) {
        let message = message.into();
        if self.warnings.iter().any(|w| w.message == message) {
            return;
        }
        log::warn!("{message}");
        self.warnings.push(ImportWarning { kind, message });
    }

    /// Whether a warning of this kind was recorded.
    pub fn has(&self, kind: WarningKind) -> bool {
        self.warnings.iter().any(|w| w.kind == kind)
    }

    /// The warning messages, in order.
    pub fn messages(&self) -> Vec<String> {
        self.warnings.iter().map(|w| w.message.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn identical_warning_is_recorded_once() {
        let mut r = ImportReport::default();
        r.warn(WarningKind::UvsMissing, "a.obj: no uvs");
        r.warn(WarningKind::UvsMissing, "a.obj: no uvs");
        assert_eq!(r.warnings.len(), 1, "a repeated warning must be kept once");
    }

    #[test]
    fn warning_codes_round_trip() {
        for code in 0..20 {
            let kind = WarningKind::from_code(code);
            if kind != WarningKind::Other {
                assert_eq!(kind.code(), code, "code {code} must map back to itself");
            }
        }
    }
}
