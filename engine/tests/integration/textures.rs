//! Texture rows of `shared/BAD-INPUTS.md` with committed fixtures.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use engine::assets::{Assets, ColorSpace, TextureData, TextureRole, load_texture};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

#[test]
fn png_named_jpg_loads_with_a_3x5_mip_chain() {
    let t = load_texture(&fixture("png_named.jpg"), ColorSpace::Srgb, 8192).unwrap();
    let sizes: Vec<_> = t.mips.iter().map(|m| (m.width, m.height)).collect();
    assert_eq!(sizes, vec![(3, 5), (1, 2), (1, 1)]);
    assert_eq!(&t.mips[0].data[..4], &[0x10, 0x20, 0x30, 0xff]);
}

#[test]
fn grey_png_stays_grey() {
    let t = load_texture(&fixture("grey.png"), ColorSpace::Linear, 8192).unwrap();
    assert_eq!(
        &t.mips[0].data[..4],
        &[0x40, 0x40, 0x40, 0xff],
        "grey must not render red"
    );
}

#[test]
fn broken_files_are_errors_with_path_and_get_one_fallback() {
    for name in ["zero_bytes.png", "truncated.png", "does_not_exist.png"] {
        let e = load_texture(&fixture(name), ColorSpace::Srgb, 8192).unwrap_err();
        assert!(e.to_string().contains(name), "error must name {name}: {e}");
    }
    let mut assets = Assets::<TextureData>::default();
    let (h, first) = assets.load_texture(&fixture("truncated.png"), TextureRole::Diffuse, 8192);
    assert!(first.is_some(), "first use reports the error");
    let (h2, second) = assets.load_texture(&fixture("truncated.png"), TextureRole::Diffuse, 8192);
    assert_eq!(h, h2);
    assert!(second.is_none(), "one warning per broken path, not per use");
    assert_eq!(
        assets.get(h).unwrap(),
        &TextureData::fallback(TextureRole::Diffuse),
        "white diffuse"
    );
}

#[test]
fn same_texture_file_is_shared() {
    let mut assets = Assets::<TextureData>::default();
    let (a, _) = assets.load_texture(&fixture("grey.png"), TextureRole::Diffuse, 8192);
    let (b, _) = assets.load_texture(&fixture("grey.png"), TextureRole::Diffuse, 8192);
    assert_eq!(a, b);
    assert_eq!(assets.len(), 1, "loaded once");
}
