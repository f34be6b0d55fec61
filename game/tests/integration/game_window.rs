//! End-to-end test of the game in a real window: it starts its own Xvfb server on a free
//! display, runs the game binary there (winit window, lavapipe or any Vulkan adapter) with a
//! scripted flight, resizes the window through the X server, closes it as a window manager
//! would, and checks the screenshots, the `--stats` line and the exit.
//!
//! Needs `Xvfb` (package `xvfb`) and a Vulkan adapter. Without Xvfb, or without an adapter,
//! the test prints one line and passes, unless `ENGINE_REQUIRE_GPU=1` (CI) makes it fail.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use image::RgbaImage;
use std::{
    io::{BufRead, BufReader},
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    time::{Duration, Instant},
};
use x11rb::{
    connection::{Connection, RequestConnection},
    protocol::xproto::{self, ConnectionExt as _},
    rust_connection::RustConnection,
};

/// The window's first size and the size the test resizes it to.
const FIRST: (u32, u32) = (480, 270);
const RESIZED: (u32, u32) = (400, 300);
/// How long any one stage may take (a debug build on a busy software rasteriser is slow).
const STAGE_TIMEOUT: Duration = Duration::from_secs(240);

fn required() -> bool {
    std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// Prints the one skip line, or fails when CI requires the test to run.
fn skip(why: &str) {
    assert!(!required(), "ENGINE_REQUIRE_GPU=1 but {why}");
    eprintln!("skipped the windowed end-to-end test: {why} (CI sets ENGINE_REQUIRE_GPU=1)");
}

/// A process killed when the test ends, however it ends.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// An Xvfb server on the first free display (`-displayfd` lets the server pick it and tell us).
struct Xvfb {
    _server: Reaped,
    display: String,
}

fn start_xvfb() -> Result<Xvfb, String> {
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x720x24",
            "-nolisten",
            "tcp",
            "-noreset",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("Xvfb does not start ({e}); install the `xvfb` package"))?;
    let stdout = child.stdout.take().expect("piped stdout");
    let server = Reaped(child);
    let mut line = String::new();
    BufReader::new(stdout)
        .read_line(&mut line)
        .map_err(|e| format!("Xvfb did not report its display: {e}"))?;
    let number: u32 = line.trim().parse().map_err(|_| {
        format!(
            "Xvfb reported `{}` instead of a display number",
            line.trim()
        )
    })?;
    Ok(Xvfb {
        _server: server,
        display: format!(":{number}"),
    })
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Waits until `ready` gives a value, the game exits (an error with its stderr) or the stage
/// times out.
fn wait_for<T>(
    what: &str,
    game: &mut Reaped,
    stderr: &Path,
    mut ready: impl FnMut() -> Option<T>,
) -> T {
    let start = Instant::now();
    loop {
        if let Some(value) = ready() {
            return value;
        }
        if let Ok(Some(status)) = game.0.try_wait() {
            let log = std::fs::read_to_string(stderr).unwrap_or_default();
            panic!("the game exited ({status}) while waiting for {what}; stderr:\n{log}");
        }
        assert!(
            start.elapsed() < STAGE_TIMEOUT,
            "timed out after {STAGE_TIMEOUT:?} waiting for {what}; stderr:\n{}",
            std::fs::read_to_string(stderr).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A top-level window whose name is `title`.
/// XTEST's FakeInput: pointer motion or a button, as if from the real device (winit reads
/// input through XInput2, which ignores events sent with SendEvent). Written out here rather
/// than through x11rb's `xtest` feature, which would give the x11rb that winit uses in the game
/// other features than `cargo build -p game` gives it, and so a second build of the window layer.
fn xtest_fake_input(
    conn: &RustConnection,
    kind: u8,
    detail: u8,
    root: xproto::Window,
    x: i16,
    y: i16,
) {
    let major = conn
        .extension_information("XTEST")
        .expect("query XTEST")
        .expect("the X server has XTEST")
        .major_opcode;
    const FAKE_INPUT: u8 = 2;
    let mut request = [0u8; 36];
    request[0] = major;
    request[1] = FAKE_INPUT;
    request[2..4].copy_from_slice(&9u16.to_ne_bytes()); // length in 4-byte units
    request[4] = kind;
    request[5] = detail;
    // time 0 (now) at 8..12
    request[12..16].copy_from_slice(&root.to_ne_bytes());
    request[24..26].copy_from_slice(&x.to_ne_bytes());
    request[26..28].copy_from_slice(&y.to_ne_bytes());
    // device 0 at 35: the core pointer
    conn.send_request_without_reply(&[std::io::IoSlice::new(&request)], Vec::new())
        .expect("send FakeInput");
    conn.flush().expect("flush FakeInput");
}

fn find_window(conn: &RustConnection, root: xproto::Window, title: &str) -> Option<xproto::Window> {
    let tree = conn.query_tree(root).ok()?.reply().ok()?;
    tree.children.into_iter().find(|&w| {
        conn.get_property(
            false,
            w,
            xproto::AtomEnum::WM_NAME,
            xproto::AtomEnum::ANY,
            0,
            256,
        )
        .ok()
        .and_then(|c| c.reply().ok())
        .is_some_and(|p| p.value == title.as_bytes())
    })
}

fn atom(conn: &RustConnection, name: &str) -> xproto::Atom {
    conn.intern_atom(false, name.as_bytes())
        .expect("intern_atom")
        .reply()
        .expect("atom reply")
        .atom
}

/// The saved `screenshot-N.png` files in `dir`, by N.
fn shots(dir: &Path) -> Vec<(u32, PathBuf)> {
    let mut found: Vec<(u32, PathBuf)> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let n = name.strip_prefix("screenshot-")?.strip_suffix(".png")?;
                    Some((n.parse().ok()?, e.path()))
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

fn load(path: &Path) -> RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

/// Share of the pixels in rows `rows` whose colour changed by more than `threshold` in a
/// channel between `a` and `b`.
fn changed_share(a: &RgbaImage, b: &RgbaImage, rows: std::ops::Range<u32>, threshold: u8) -> f64 {
    let w = a.width();
    let mut changed = 0usize;
    for y in rows.clone() {
        for x in 0..w {
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            if (0..3).any(|c| p[c].abs_diff(q[c]) > threshold) {
                changed += 1;
            }
        }
    }
    changed as f64 / (rows.len() as f64 * f64::from(w))
}

/// Share of the pixels in the rectangle `x` × `y` whose colour changed by more than
/// `threshold` in a channel between `a` and `b`.
fn changed_share_in(
    a: &RgbaImage,
    b: &RgbaImage,
    x: std::ops::Range<u32>,
    y: std::ops::Range<u32>,
    threshold: u8,
) -> f64 {
    let mut changed = 0usize;
    for yy in y.clone() {
        for xx in x.clone() {
            let (p, q) = (a.get_pixel(xx, yy).0, b.get_pixel(xx, yy).0);
            if (0..3).any(|c| p[c].abs_diff(q[c]) > threshold) {
                changed += 1;
            }
        }
    }
    changed as f64 / (x.len() * y.len()) as f64
}

/// Share of the pixels in a rectangle that are egui's dark, neutral window fill.
fn panel_share(img: &RgbaImage, x: std::ops::Range<u32>, y: std::ops::Range<u32>) -> f64 {
    let mut hits = 0usize;
    for yy in y.clone() {
        for xx in x.clone() {
            let p = img.get_pixel(xx, yy).0;
            let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
            if hi - lo <= 3 && (20..=40).contains(&hi) {
                hits += 1;
            }
        }
    }
    hits as f64 / (x.len() * y.len()) as f64
}

fn distinct_colours(img: &RgbaImage, rows: std::ops::Range<u32>) -> usize {
    let mut colours: Vec<[u8; 4]> = rows
        .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect();
    colours.sort_unstable();
    colours.dedup();
    colours.len()
}

#[test]
fn the_game_flies_opens_the_panel_screenshots_resizes_and_closes_in_a_real_window() {
    let xvfb = match start_xvfb() {
        Ok(x) => x,
        Err(why) => return skip(&why),
    };
    let dir = std::env::temp_dir().join(format!("game-window-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("xdg")).unwrap();
    // A shot from an earlier session: F12 must not overwrite it.
    std::fs::write(dir.join("screenshot-1.png"), b"an earlier shot").unwrap();
    let final_png = dir.join("final.png");
    let (stdout_path, stderr_path) = (dir.join("stdout.txt"), dir.join("stderr.txt"));
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/cockpit.ron");
    let size = format!("{}x{}", FIRST.0, FIRST.1);
    let mut game = Reaped(
        Command::new(env!("CARGO_BIN_EXE_game"))
            .args(["--scene".as_ref(), scene.as_os_str()])
            .args(["--size", &size, "--stats"])
            .args(["--input".as_ref(), fixture("window_flight.txt").as_os_str()])
            .args(["--screenshot".as_ref(), final_png.as_os_str()])
            .current_dir(&dir)
            .env("DISPLAY", &xvfb.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("WGPU_BACKEND", "vulkan")
            .env("XDG_RUNTIME_DIR", dir.join("xdg"))
            .env("RUST_LOG", "warn,game=info")
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&stdout_path).unwrap())
            .stderr(std::fs::File::create(&stderr_path).unwrap())
            .spawn()
            .expect("the game binary starts"),
    );

    let (conn, screen) = x11rb::connect(Some(&xvfb.display)).expect("connect to Xvfb");
    let root = conn.setup().roots[screen].root;
    let start = Instant::now();
    let window = loop {
        if let Some(w) = find_window(&conn, root, "cockpit") {
            break w;
        }
        if let Ok(Some(status)) = game.0.try_wait() {
            let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
            if stderr.contains("adapter") && !required() {
                return skip(&format!(
                    "no GPU adapter for the window ({})",
                    stderr.trim()
                ));
            }
            panic!("the game exited ({status}) before its window appeared:\n{stderr}");
        }
        assert!(
            start.elapsed() < STAGE_TIMEOUT,
            "no window named `cockpit` appeared"
        );
        std::thread::sleep(Duration::from_millis(50));
    };

    // The scripted part: start, fly, open the panel; a shot after each.
    let taken = wait_for(
        "the first three F12 screenshots",
        &mut game,
        &stderr_path,
        || {
            let s = shots(&dir);
            (s.len() >= 4).then_some(s)
        },
    );
    assert_eq!(
        std::fs::read(dir.join("screenshot-1.png")).unwrap(),
        b"an earlier shot",
        "F12 never overwrites an earlier screenshot"
    );
    let names: Vec<u32> = taken.iter().map(|(n, _)| *n).take(4).collect();
    assert_eq!(names, [1, 2, 3, 4], "F12 takes the next free numbers");
    let (start_shot, flown, panel) = (load(&taken[1].1), load(&taken[2].1), load(&taken[3].1));
    for img in [&start_shot, &flown, &panel] {
        assert_eq!(img.dimensions(), FIRST, "shots are the window's size");
    }
    let (_, h) = FIRST;
    assert!(
        distinct_colours(&start_shot, h * 3 / 4..h) > 200,
        "the cockpit fills the lower part with a real picture"
    );
    let bottom = changed_share(&start_shot, &flown, h * 3 / 4..h, 8);
    // The world above the cockpit, right of where the panel will open, below the notices.
    let upper = changed_share_in(
        &start_shot,
        &flown,
        FIRST.0 * 2 / 3..FIRST.0,
        h / 6..h / 2,
        8,
    );
    assert!(
        bottom < 0.05,
        "the camera-attached cockpit stays put while flying: {bottom:.3} of the bottom quarter changed"
    );
    assert!(
        upper > 0.02,
        "thirty frames of W move the world: only {upper:.3} of the upper right changed"
    );
    let panel_now = panel_share(&panel, 40..260, 60..200);
    let panel_before = panel_share(&flown, 40..260, 60..200);
    assert!(
        panel_now > 0.4 && panel_before < 0.2,
        "after Esc the tweak panel covers the top left: {panel_now:.2} of it is panel (before: {panel_before:.2})"
    );

    // Resize through the X server; the window keeps rendering at the new size.
    conn.configure_window(
        window,
        &xproto::ConfigureWindowAux::new()
            .width(RESIZED.0)
            .height(RESIZED.1),
    )
    .unwrap();
    conn.flush().unwrap();
    let seen = taken.len();
    let resized = wait_for(
        "a screenshot at the new size",
        &mut game,
        &stderr_path,
        || {
            shots(&dir)
                .into_iter()
                .skip(seen)
                .map(|(_, p)| p)
                .find(|p| image::image_dimensions(p).is_ok_and(|d| d == RESIZED))
        },
    );
    let resized_shot = load(&resized);
    assert!(
        distinct_colours(&resized_shot, RESIZED.1 * 3 / 4..RESIZED.1) > 200,
        "after the resize the frame is still a real picture"
    );
    assert!(
        panel_share(&resized_shot, 40..260, 60..200) < 0.2,
        "Tab flies again: the panel is closed"
    );

    // Give the window the focus, then take it away: the cursor is released (the panel opens)
    // and stays released, frame after frame, until a click.
    let seen = shots(&dir).len();
    conn.set_input_focus(xproto::InputFocus::PARENT, window, x11rb::CURRENT_TIME)
        .unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    conn.set_input_focus(xproto::InputFocus::POINTER_ROOT, root, x11rb::CURRENT_TIME)
        .unwrap();
    conn.flush().unwrap();
    let after_focus = wait_for(
        "two screenshots after the focus was lost",
        &mut game,
        &stderr_path,
        || {
            let s: Vec<PathBuf> = shots(&dir).into_iter().skip(seen).map(|(_, p)| p).collect();
            (s.len() >= 3).then_some(s)
        },
    );
    // The first may have been taken before the focus events arrived; the later ones not.
    for path in &after_focus[1..3] {
        let share = panel_share(&load(path), 40..260, 60..200);
        assert!(
            share > 0.4,
            "{}: after the focus was lost the panel stays open ({share:.2} of the top left is panel)",
            path.display()
        );
    }

    // A click into the world (right of the panel, which at this size reaches x ≈ 315, and below
    // the screenshot notice) grabs the cursor again: the panel closes.
    let seen = shots(&dir).len();
    let (w, h) = RESIZED;
    let at = conn
        .translate_coordinates(window, root, (w - 25) as i16, (h / 3) as i16)
        .unwrap()
        .reply()
        .expect("the window's position on the screen");
    // Move first and let a few frames pass, as a player's hand would: the overlay decides
    // whether a click is its own from where it last saw the pointer.
    xtest_fake_input(
        &conn,
        xproto::MOTION_NOTIFY_EVENT,
        0,
        root,
        at.dst_x,
        at.dst_y,
    );
    wait_for(
        "a screenshot after the pointer moved into the world",
        &mut game,
        &stderr_path,
        || (shots(&dir).len() > seen).then_some(()),
    );
    let seen = shots(&dir).len();
    for kind in [xproto::BUTTON_PRESS_EVENT, xproto::BUTTON_RELEASE_EVENT] {
        xtest_fake_input(&conn, kind, 1, root, at.dst_x, at.dst_y);
        std::thread::sleep(Duration::from_millis(300));
    }
    let after_click = wait_for(
        "two screenshots after a click into the world",
        &mut game,
        &stderr_path,
        || {
            let s: Vec<PathBuf> = shots(&dir).into_iter().skip(seen).map(|(_, p)| p).collect();
            (s.len() >= 3).then_some(s)
        },
    );
    for path in &after_click[1..3] {
        let share = panel_share(&load(path), 40..260, 60..200);
        assert!(
            share < 0.2,
            "{}: a click into the world flies again and closes the panel ({share:.2} of the top left is panel)",
            path.display()
        );
    }

    // Close it as a window manager would; the game writes --screenshot and --stats at exit.
    let (protocols, delete) = (atom(&conn, "WM_PROTOCOLS"), atom(&conn, "WM_DELETE_WINDOW"));
    let close = xproto::ClientMessageEvent::new(32, window, protocols, [delete, 0, 0, 0, 0]);
    conn.send_event(false, window, xproto::EventMask::NO_EVENT, close)
        .unwrap();
    conn.flush().unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = game.0.try_wait().unwrap() {
            break status;
        }
        assert!(
            start.elapsed() < STAGE_TIMEOUT,
            "the game did not exit after WM_DELETE_WINDOW"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    let stdout = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    assert!(!stderr.contains("panicked"), "never a panic: {stderr}");
    assert!(
        status.success(),
        "closing the window exits 0 ({status}): {stderr}"
    );
    assert!(
        stderr.contains("screenshot saved to"),
        "F12 says where the shot went: {stderr}"
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "one --stats line on stdout: {stdout}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert!(
        v["frames"].as_u64().is_some_and(|f| f > 60),
        "the window ran past the scripted part: {v}"
    );
    assert!(v["draw_calls"].as_u64().is_some_and(|d| d > 0), "{v}");
    assert!(v["mean_frame_ms"].as_f64().is_some_and(|m| m > 0.0), "{v}");
    let last = load(&final_png);
    assert_eq!(
        last.dimensions(),
        RESIZED,
        "--screenshot is the last frame, at the window's size when it closed"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
