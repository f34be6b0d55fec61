//! The command line.
use clap::Parser;
use std::path::PathBuf;

/// The flyable cockpit demo.
///
/// Without `--headless` it opens a window; with it, it renders N frames at a fixed 1/60 s step
/// into an offscreen target and can save the last one.
#[derive(Parser, Debug, Clone)]
#[command(name = "game", version, about)]
pub struct Cli {
    /// The scene to load (RON).
    #[arg(long, value_name = "FILE", default_value_os_t = default_scene())]
    pub scene: PathBuf,
    /// Render without a window, at a fixed time step of 1/60 s per frame.
    #[arg(long)]
    pub headless: bool,
    /// Frames to run headless (default 1); in a window, exit after this many frames. At
    /// least 1: `--frames 0` is a usage error.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// Render size for --headless, and the window's initial size.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
    pub size: Size,
    /// Write the last frame to this PNG file.
    #[arg(long, value_name = "PATH")]
    pub screenshot: Option<PathBuf>,
    /// Scripted input: `<frame> key_down <KEY>`, `<frame> key_up <KEY>`,
    /// `<frame> mouse_move <dx> <dy>`, `<frame> mouse_down <BUTTON>`, `<frame> mouse_up
    /// <BUTTON>` (Left, Right, Middle), one a line, `#` comments.
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// The renderer's debug view: lit, normals, texcoords, world-position, depth, diffuse,
    /// specular, ambient, glow, normal-mapped.
    #[arg(long, value_name = "NAME", value_parser = parse_debug_view)]
    pub debug_view: Option<engine::render::DebugView>,
    /// Print one JSON line of frame statistics on stdout at exit.
    #[arg(long)]
    pub stats: bool,
}

/// A size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// `assets/scenes/cockpit.ron` under the working directory or its nearest ancestor that has it,
/// else beside the game binary's nearest ancestor that has it (see `find_in_ancestors`).
fn default_scene() -> PathBuf {
    let relative = PathBuf::from("assets/scenes/cockpit.ron");
    engine::assets::io::find_in_ancestors(&relative).unwrap_or(relative)
}

/// Parses `WxH`, both between 1 and 16384.
pub fn parse_size(s: &str) -> Result<Size, String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x720"))?;
    let dim = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| format!("`{v}` in `{s}` is not a whole number"))?;
        if (1..=16384).contains(&n) {
            Ok(n)
        } else {
            Err(format!("{n} in `{s}` is outside 1..=16384"))
        }
    };
    Ok(Size {
        width: dim(w)?,
        height: dim(h)?,
    })
}

fn parse_debug_view(s: &str) -> Result<engine::render::DebugView, String> {
    s.parse()
        .map_err(|e: engine::render::UnknownDebugView| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_say_why() {
        assert_eq!(
            parse_size("320x192"),
            Ok(Size {
                width: 320,
                height: 192
            })
        );
        assert!(parse_size("0x10").is_err(), "zero width is refused");
        assert!(parse_size("1280").is_err_and(|e| e.contains("WIDTHxHEIGHT")));
        assert!(parse_size("axb").is_err());
    }

    #[test]
    fn the_issue_s_command_line_parses() {
        let cli = Cli::try_parse_from([
            "game",
            "--scene",
            "s.ron",
            "--headless",
            "--frames",
            "3",
            "--size",
            "320x192",
            "--screenshot",
            "out.png",
            "--input",
            "in.txt",
            "--debug-view",
            "normals",
            "--stats",
        ]);
        let cli = cli.map_err(|e| e.to_string());
        assert!(
            cli.as_ref()
                .is_ok_and(|c| c.headless && c.stats && c.frames == Some(3)),
            "{cli:?}"
        );
        assert!(Cli::try_parse_from(["game", "--debug-view", "nope"]).is_err());
    }

    #[test]
    fn zero_frames_is_a_usage_error() {
        let zero = Cli::try_parse_from(["game", "--frames", "0"]).map_err(|e| e.kind());
        assert_eq!(
            zero.map(|c| c.frames),
            Err(clap::error::ErrorKind::ValueValidation)
        );
        let one = Cli::try_parse_from(["game", "--frames", "1"]).map_err(|e| e.to_string());
        assert_eq!(one.map(|c| c.frames), Ok(Some(1)));
    }
}
