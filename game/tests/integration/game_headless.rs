//! End-to-end tests of the game binary in `--headless` mode: scenes, scripted flights, the
//! cockpit attached to the camera, error exits and `--stats`.
//!
//! They need a GPU adapter (a software one is fine: `mesa-vulkan-drivers`). Without one each
//! test prints one line and passes, unless `ENGINE_REQUIRE_GPU=1` (CI) makes it fail.
#![allow(clippy::unwrap_used)]
use image::RgbaImage;
use std::{
    path::{Path, PathBuf},
    process::{Command, Output},
};

const SIZE: &str = "320x192";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn game(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_game"))
        .args(args)
        .current_dir(root())
        .env("RUST_LOG", "error")
        .output()
        .expect("the game binary runs")
}

/// Runs a headless frame set and returns the screenshot, or `None` (after one skip line)
/// when there is no GPU adapter and none is required.
fn render(name: &str, extra: &[&str]) -> Option<RgbaImage> {
    let dir = std::env::temp_dir().join(format!("game-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{name}.png"));
    let out_str = out.to_str().unwrap();
    let mut args = vec!["--headless", "--size", SIZE, "--screenshot", out_str];
    args.extend_from_slice(extra);
    let run = game(&args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
            panic!("ENGINE_REQUIRE_GPU=1 but the game found no adapter: {stderr}");
        }
        eprintln!(
            "skipped {name}: no GPU adapter (install mesa-vulkan-drivers; CI sets ENGINE_REQUIRE_GPU=1)"
        );
        return None;
    }
    assert!(
        run.status.success(),
        "{name}: game {args:?} failed: {stderr}"
    );
    Some(image::open(&out).unwrap().to_rgba8())
}

/// The pixels the cockpit covers: everything not magenta in the cockpit-only scene, shrunk by
/// two pixels so anti-aliased edges (which blend with the world behind) are left out.
fn cockpit_mask(cockpit_only: &RgbaImage) -> Vec<bool> {
    let (w, h) = cockpit_only.dimensions();
    let background = |x: u32, y: u32| {
        let p = cockpit_only.get_pixel(x, y).0;
        p[0] > 200 && p[1] < 60 && p[2] > 200
    };
    let mut mask = vec![false; (w * h) as usize];
    for y in 2..h.saturating_sub(2) {
        for x in 2..w.saturating_sub(2) {
            let solid = (y - 2..=y + 2).all(|yy| (x - 2..=x + 2).all(|xx| !background(xx, yy)));
            mask[(y * w + x) as usize] = solid;
        }
    }
    mask
}

fn max_channel_diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> u8 {
    (0..3).map(|c| a.0[c].abs_diff(b.0[c])).max().unwrap_or(0)
}

#[test]
fn default_scene_renders_with_the_cockpit_in_the_lower_part() {
    let Some(img) = render("default", &[]) else {
        return;
    };
    let (w, h) = img.dimensions();
    let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 500,
        "a real picture, not a flat image: {} colours",
        colours.len()
    );
    let Some(only) = render(
        "cockpit-only",
        &["--scene", fixture("cockpit_only.ron").to_str().unwrap()],
    ) else {
        return;
    };
    let mask = cockpit_mask(&only);
    let share = |rows: std::ops::Range<u32>| {
        let n = rows
            .clone()
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| mask[(y * w + x) as usize])
            .count();
        n as f64 / (rows.len() as f64 * w as f64)
    };
    let bottom = share(h * 3 / 4..h);
    let middle = share(h / 3..h * 2 / 3);
    assert!(
        bottom > 0.8,
        "the instrument panel fills the bottom quarter: {bottom:.2} of it is cockpit"
    );
    assert!(
        middle < 0.5,
        "the canopy leaves the middle open to the world: {middle:.2} of it is cockpit"
    );
}

#[test]
fn flying_forward_changes_the_world_but_not_the_cockpit() {
    let script = fixture("forward.txt");
    let script = script.to_str().unwrap();
    let Some(before) = render("forward-0", &["--frames", "1", "--input", script]) else {
        return;
    };
    let Some(after) = render("forward-60", &["--frames", "61", "--input", script]) else {
        return;
    };
    let Some(only) = render(
        "forward-mask",
        &["--scene", fixture("cockpit_only.ron").to_str().unwrap()],
    ) else {
        return;
    };
    let mask = cockpit_mask(&only);
    let (mut cockpit_changed, mut world_changed, mut cockpit_px, mut world_px) = (0, 0, 0, 0);
    for (i, (a, b)) in before.pixels().zip(after.pixels()).enumerate() {
        let d = max_channel_diff(a, b);
        if mask[i] {
            cockpit_px += 1;
            cockpit_changed += usize::from(d > 1);
        } else {
            world_px += 1;
            world_changed += usize::from(d > 8);
        }
    }
    assert!(
        cockpit_px > 10_000,
        "the mask covers the cockpit: {cockpit_px} px"
    );
    // World-space lighting and a translated camera give the same colours up to float rounding
    // of world positions, which can flip a handful of sub-pixel samples on tiny bolts: allow
    // 0.5% of the cockpit, nothing like what a moving world or light would change.
    assert!(
        cockpit_changed * 200 < cockpit_px,
        "a pure translation leaves the camera-attached, world-lit cockpit unchanged ({cockpit_changed} of {cockpit_px} px changed)"
    );
    assert!(
        world_changed * 50 > world_px,
        "60 frames of flight move the world: only {world_changed} of {world_px} world px changed"
    );
}

#[test]
fn the_same_script_renders_identically_twice() {
    let script = fixture("forward.txt");
    let args = ["--frames", "20", "--input", script.to_str().unwrap()];
    let Some(a) = render("replay-a", &args) else {
        return;
    };
    let Some(b) = render("replay-b", &args) else {
        return;
    };
    assert!(
        a.as_raw() == b.as_raw(),
        "a scripted flight replays to the same pixels"
    );
}

#[test]
fn a_gpu_device_lost_mid_flight_is_replaced_and_the_flight_goes_on() {
    // F9 at frame 3 destroys the device; frame 4 is drawn on a new one, with every asset read
    // again from its file. Six frames end on the same picture as without the loss.
    let script = fixture("lose_device.txt");
    let lost = ["--frames", "6", "--input", script.to_str().unwrap()];
    let Some(a) = render("device-lost", &lost) else {
        return;
    };
    let Some(b) = render("device-kept", &["--frames", "6"]) else {
        return;
    };
    assert!(
        a.as_raw() == b.as_raw(),
        "the frames after the loss are the frames without it"
    );
}

#[test]
fn a_turn_changes_the_cockpit_lighting() {
    let Some(still) = render("turn-0", &["--frames", "2"]) else {
        return;
    };
    let script = fixture("turn.txt");
    let Some(turned) = render(
        "turn-1",
        &["--frames", "2", "--input", script.to_str().unwrap()],
    ) else {
        return;
    };
    let Some(only) = render(
        "turn-mask",
        &["--scene", fixture("cockpit_only.ron").to_str().unwrap()],
    ) else {
        return;
    };
    let mask = cockpit_mask(&only);
    let changed = still
        .pixels()
        .zip(turned.pixels())
        .zip(&mask)
        .filter(|((a, b), m)| **m && max_channel_diff(a, b) > 4)
        .count();
    let total = mask.iter().filter(|m| **m).count();
    assert!(
        changed * 20 > total,
        "turning 57° moves the sun across the cockpit: only {changed} of {total} cockpit px changed"
    );
}

#[test]
fn bad_scene_and_input_files_exit_1_naming_the_file_and_line() {
    let cases = [
        (
            vec!["--scene", "game/tests/fixtures/bad_syntax.ron"],
            "bad_syntax.ron:3:",
        ),
        (
            vec!["--scene", "game/tests/fixtures/bad_parent.ron"],
            "bad_parent.ron:4:",
        ),
        (
            vec!["--scene", "game/tests/fixtures/missing.ron"],
            "missing.ron",
        ),
        (
            vec!["--input", "game/tests/fixtures/bad_event.txt"],
            "bad_event.txt:3:",
        ),
        (
            vec!["--input", "game/tests/fixtures/missing.txt"],
            "missing.txt",
        ),
    ];
    for (mut args, want) in cases {
        args.push("--headless");
        let run = game(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(
            run.status.code(),
            Some(1),
            "{args:?} exits 1; stderr: {stderr}"
        );
        assert!(
            stderr
                .lines()
                .any(|l| l.starts_with("error: ") && l.contains(want)),
            "{args:?}: an `error:` line naming {want}; got {stderr}"
        );
        assert!(!stderr.contains("panicked"), "never a panic: {stderr}");
    }
    let usage = game(&["--size", "12"]);
    assert_eq!(
        usage.status.code(),
        Some(2),
        "a usage error is clap's exit 2"
    );
    let zero = game(&["--headless", "--frames", "0"]);
    assert_eq!(zero.status.code(), Some(2), "--frames 0 is a usage error");
}

#[test]
fn an_unwritable_screenshot_path_fails_before_anything_runs() {
    let bad = "/nonexistent-dir/shot.png";
    // Headless, and in a window with no display: the path is checked first, so the error is
    // about the path, not about the missing display.
    for args in [vec!["--headless"], vec![]] {
        let mut args = args;
        args.extend(["--screenshot", bad]);
        let run = Command::new(env!("CARGO_BIN_EXE_game"))
            .args(&args)
            .current_dir(root())
            .env("RUST_LOG", "error")
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr
                .lines()
                .any(|l| l.starts_with("error: ") && l.contains(bad)),
            "{args:?}: an `error:` line naming {bad}: {stderr}"
        );
        assert!(!stderr.contains("display"), "{args:?}: {stderr}");
    }
}

#[test]
fn scripted_f_keys_and_debug_views_act_as_in_the_window() {
    let dir = std::env::temp_dir().join(format!("game-keys-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = root().join("assets/scenes/cockpit.ron");
    let run = Command::new(env!("CARGO_BIN_EXE_game"))
        .args(["--headless", "--size", SIZE, "--frames", "12"])
        .args(["--scene".as_ref(), scene.as_os_str()])
        .args(["--input".as_ref(), fixture("keys.txt").as_os_str()])
        .current_dir(&dir)
        .env("RUST_LOG", "warn,game=info")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        assert!(
            !std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1"),
            "ENGINE_REQUIRE_GPU=1 but no adapter: {stderr}"
        );
        eprintln!("skipped scripted keys: no GPU adapter");
        return;
    }
    assert!(run.status.success(), "{stderr}");
    for (key, line) in [
        ("F12", "screenshot saved to"),
        ("F6", "cockpit.ron: reloaded"),
        ("F5", "shaders reloaded"),
    ] {
        assert!(stderr.contains(line), "{key} logs `{line}`: {stderr}");
    }
    let normals = image::open(dir.join("screenshot-1.png"))
        .unwrap()
        .to_rgba8();
    let lit = image::open(dir.join("screenshot-2.png"))
        .unwrap()
        .to_rgba8();
    assert!(
        !dir.join("screenshot-3.png").exists(),
        "one file per F12 press"
    );
    let Some(reference) = render("keys-normals", &["--debug-view", "normals"]) else {
        return;
    };
    let Some(reference_lit) = render("keys-lit", &[]) else {
        return;
    };
    let close = |a: &RgbaImage, b: &RgbaImage| {
        let off = a
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| max_channel_diff(p, q) > 2)
            .count();
        off * 100 < a.pixels().len()
    };
    assert_eq!(normals.dimensions(), (320, 192), "F12 shots are --size");
    assert!(
        close(&normals, &reference),
        "Digit2 then F12 shows what --debug-view normals shows"
    );
    assert!(close(&lit, &reference_lit), "Digit1 goes back to lit");
    assert!(!close(&normals, &lit), "the two views differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stats_prints_one_json_line_and_the_stress_scene_is_culled_and_batched() {
    let run = game(&[
        "--headless",
        "--size",
        "64x64",
        "--frames",
        "2",
        "--stats",
        "--scene",
        "assets/scenes/stress.ron",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
            panic!("ENGINE_REQUIRE_GPU=1 but no adapter: {stderr}");
        }
        eprintln!("skipped stats: no GPU adapter");
        return;
    }
    assert!(run.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "exactly one line on stdout: {stdout}");
    assert!(
        lines[0].starts_with("{\"frames\":2,\"draw_calls\":"),
        "documented key order: {}",
        lines[0]
    );
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    // 10,000 asteroids surround the camera: the frustum keeps only those in view.
    let instances = v["instances"].as_u64().unwrap();
    assert!(
        (500..10_000).contains(&instances),
        "of 10,000 asteroids and the cockpit, only those in view are drawn: {v}"
    );
    assert!(
        v["draw_calls"].as_u64().unwrap() <= 20,
        "batched into a handful of draws: {v}"
    );
    for key in ["triangles", "mean_frame_ms", "p95_frame_ms"] {
        assert!(v[key].is_number(), "{key} in {v}");
    }
}

/// Runs `combat.ron` headless with the firing script for `frames` frames; returns the last
/// frame and the `--stats` line, or `None` without an adapter.
fn combat_run(name: &str, frames: u32) -> Option<(RgbaImage, serde_json::Value)> {
    let dir = std::env::temp_dir().join(format!("game-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{name}.png"));
    let frames = frames.to_string();
    let script = fixture("combat_fire.txt");
    let args = [
        "--headless",
        "--size",
        SIZE,
        "--scene",
        "assets/scenes/combat.ron",
        "--input",
        script.to_str().unwrap(),
        "--frames",
        &frames,
        "--stats",
        "--screenshot",
        out.to_str().unwrap(),
    ];
    let run = game(&args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
            panic!("ENGINE_REQUIRE_GPU=1 but the game found no adapter: {stderr}");
        }
        eprintln!("skipped {name}: no GPU adapter");
        return None;
    }
    assert!(
        run.status.success(),
        "{name}: game {args:?} failed: {stderr}"
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    let stats: serde_json::Value =
        serde_json::from_str(line).unwrap_or_else(|e| panic!("{name}: `{line}` is not JSON: {e}"));
    Some((image::open(&out).unwrap().to_rgba8(), stats))
}

#[test]
fn combat_a_scripted_volley_destroys_the_drone_ahead_the_same_way_every_run() {
    // The script holds the trigger from frame 5; the drone waits 100 units ahead. The first
    // volley of two 25-point bolts at 320 units/s reaches it in about 19 frames.
    let Some((_, before)) = combat_run("combat-12", 12) else {
        return;
    };
    assert_eq!(
        before["kills"], 0,
        "the bolts are still in flight: {before}"
    );
    assert_eq!(
        before["shots"], 2,
        "one volley of two guns by frame 12: {before}"
    );
    let Some((first, stats)) = combat_run("combat-a", 40) else {
        return;
    };
    let Some((second, again)) = combat_run("combat-b", 40) else {
        return;
    };
    assert_eq!(stats["kills"], 1, "{stats}");
    assert_eq!(stats["hull"], 100.0, "nothing hit the player yet: {stats}");
    assert!(stats["shots"].as_u64().is_some_and(|s| s >= 4), "{stats}");
    for key in [
        "kills",
        "shots",
        "hull",
        "instances",
        "triangles",
        "draw_calls",
    ] {
        assert_eq!(stats[key], again[key], "{key}: {stats} vs {again}");
    }
    assert!(
        first.as_raw() == second.as_raw(),
        "the same script renders identically twice"
    );
    // The explosion glows where the drone was: bright warm pixels near the centre.
    let (w, h) = first.dimensions();
    let hot = (h / 3..2 * h / 3)
        .flat_map(|y| (w / 3..2 * w / 3).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = first.get_pixel(x, y).0;
            p[0] > 200 && p[1] > 90 && p[2] < 160
        })
        .count();
    assert!(hot > 10, "a fireball at the centre: {hot} hot pixels");
}

#[test]
fn a_scripted_flight_across_the_terrain_low_and_high_stays_inside_the_triangle_budget() {
    let scene = fixture("terrain_flight.ron");
    let script = fixture("terrain_flight.txt");
    let run = game(&[
        "--headless",
        "--size",
        "160x96",
        "--frames",
        "260",
        "--stats",
        "--scene",
        scene.to_str().unwrap(),
        "--input",
        script.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
            panic!("ENGINE_REQUIRE_GPU=1 but no adapter: {stderr}");
        }
        eprintln!("skipped terrain flight: no GPU adapter");
        return;
    }
    assert!(run.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let low = v["min_ground_clearance"].as_f64().unwrap();
    let high = v["max_ground_clearance"].as_f64().unwrap();
    assert!(
        (2.0 - 1e-3..5.0).contains(&low),
        "the dive skims the ground and never goes under its 2-unit clearance: {v}"
    );
    assert!(high > 500.0, "the flight also crosses high: {v}");
    let most = v["max_terrain_triangles"].as_u64().unwrap();
    assert!(
        (10_000..=300_000).contains(&most),
        "every frame draws the terrain within the budget (the full field is 2 million): {v}"
    );
}
