//! Golden images: `tests/golden/<case>.png`, compared with a per-channel tolerance and a budget
//! of differing pixels; `UPDATE_GOLDEN=1` rewrites them, a missing one fails.
use anyhow::{Result, bail};
use image::RgbaImage;
use std::path::{Path, PathBuf};

/// The folder of the references, `tests/golden/`.
pub(crate) fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

/// Compares with `tests/golden/<case>.png`: a channel may differ by 3/255, and at most 1/500 of
/// the pixels may exceed it. On failure writes `<case>-actual.png` and `<case>-diff.png`.
pub(crate) fn check_golden(case: &str, actual: &RgbaImage) -> Result<()> {
    let tolerance = 3u8;
    let budget = (actual.width() * actual.height()) as usize / 500;
    let dir = golden_dir();
    let reference = dir.join(format!("{case}.png"));
    let actual_path = dir.join(format!("{case}-actual.png"));
    let diff_path = dir.join(format!("{case}-diff.png"));
    if std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        actual.save(&reference)?;
        let _ = std::fs::remove_file(&actual_path);
        let _ = std::fs::remove_file(&diff_path);
        return Ok(());
    }
    let expected = match image::open(&reference) {
        Ok(i) => i.to_rgba8(),
        Err(e) => {
            actual.save(&actual_path)?;
            bail!(
                "missing golden {} ({e}); actual written to {}; run with UPDATE_GOLDEN=1 to accept",
                reference.display(),
                actual_path.display()
            );
        }
    };
    if expected.dimensions() != actual.dimensions() {
        actual.save(&actual_path)?;
        bail!(
            "{case}: size {:?} != reference {:?}",
            actual.dimensions(),
            expected.dimensions()
        );
    }
    let mut diff = RgbaImage::new(actual.width(), actual.height());
    let mut bad = 0usize;
    let mut worst = 0u8;
    for (x, y, a) in actual.enumerate_pixels() {
        let e = expected.get_pixel(x, y);
        let d = (0..4).map(|c| a[c].abs_diff(e[c])).max().unwrap_or(0);
        worst = worst.max(d);
        if d > tolerance {
            bad += 1;
            diff.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        } else {
            let g = a[0] / 4;
            diff.put_pixel(x, y, image::Rgba([g, g, g, 255]));
        }
    }
    if bad > budget {
        actual.save(&actual_path)?;
        diff.save(&diff_path)?;
        bail!(
            "{case}: {bad} pixels differ by more than {tolerance}/255 (budget {budget}, worst {worst}); see {} and {}",
            actual_path.display(),
            diff_path.display()
        );
    }
    let _ = std::fs::remove_file(&actual_path);
    let _ = std::fs::remove_file(&diff_path);
    Ok(())
}
