//! The documentation's commands and examples match the repository: the README's input-script
//! example is the committed file it names, and `.ci/doc-commands` (which CI uses to run every
//! documented command) finds the README's commands and adapts the windowed and the long ones.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::{path::PathBuf, process::Command};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn the_readme_input_script_is_the_committed_one() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let marker = "This is `game/scripts/fly.txt`:";
    let after = readme
        .split_once(marker)
        .map(|(_, rest)| rest)
        .expect("the README introduces the example script");
    let block = after
        .split_once("```text\n")
        .and_then(|(_, rest)| rest.split_once("```"))
        .map(|(block, _)| block)
        .expect("a ```text block follows");
    let file = std::fs::read_to_string(root().join("game/scripts/fly.txt")).unwrap();
    assert_eq!(block, file, "README.md shows game/scripts/fly.txt as it is");
}

#[test]
fn ci_finds_and_adapts_the_documented_commands() {
    let out = Command::new("bash")
        .arg(root().join(".ci/doc-commands"))
        .arg("--list")
        .current_dir(root())
        .output();
    let Ok(out) = out else {
        eprintln!("skipped: no bash to run .ci/doc-commands");
        return;
    };
    let listing = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{listing}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        readme.contains("cargo run --release -p game     # the demo"),
        "the README's first command"
    );
    let lines: Vec<&str> = listing.lines().collect();
    for (verb, want) in [
        // The demo opens a window: CI runs it headless for three frames.
        (
            "run",
            "cargo run --release -p game -- --headless --frames 3",
        ),
        ("skip", "cargo test --workspace   (.ci/run runs it)"),
        // A game command of more than three frames runs three in CI.
        (
            "run",
            "cargo run --release -p game -- --headless --frames 3 --input game/scripts/fly.txt --screenshot out.png",
        ),
    ] {
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with(&format!("{verb:<4} README.md:"))
                    && l.ends_with(&format!(": {want}"))),
            "`{verb} README.md:N: {want}` in:\n{listing}"
        );
    }
    assert!(!listing.contains("FAIL"), "{listing}");
}
