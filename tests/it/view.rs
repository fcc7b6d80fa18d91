//! `litmus view` through the real binary, in a window on an X server each test starts for
//! itself (Xvfb) and stops: the window's pixels, read back with `xwd`, equal what `litmus
//! render` writes for the same scene, size, shading and camera, on lavapipe and SwiftShader;
//! after a resize; after a saved edit (shown within a second), across a broken edit; after the
//! shading keys; and `S` saves a scene file whose render is the saved PNG. Keys and drags are
//! synthesized with xdotool. Every viewer runs with the validation layer and must exit 0.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::temp_dir;
use litmus::pixels::Rgba8;

/// An X server of this test's own, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Option<Xvfb> {
        if !common::require(
            common::on_path("Xvfb").is_some()
                && common::on_path("xdotool").is_some()
                && common::on_path("xwd").is_some(),
            "Xvfb, xdotool and xwd",
            "apt-get install xvfb xdotool x11-apps",
        ) {
            return None;
        }
        // A display number nobody holds: this process's tests each take their own, and
        // another process's (or user's) server is skipped by its lock file.
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        for _ in 0..40 {
            let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            let number = 140 + (std::process::id() as usize * 13 + n) % 800;
            if Path::new(&format!("/tmp/.X{number}-lock")).exists() {
                continue;
            }
            let mut child = Command::new("Xvfb")
                .args([
                    &format!(":{number}"),
                    "-screen",
                    "0",
                    "1280x1024x24",
                    "-nolisten",
                    "tcp",
                    "-noreset",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("Xvfb starts");
            let socket = format!("/tmp/.X11-unix/X{number}");
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(10) {
                if child.try_wait().unwrap().is_some() {
                    break; // lost the race for this number to another process
                }
                if Path::new(&socket).exists()
                    && Path::new(&format!("/tmp/.X{number}-lock")).exists()
                {
                    return Some(Xvfb {
                        child,
                        display: format!(":{number}"),
                    });
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        panic!("no X display number was free for Xvfb");
    }

    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY");
        c
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A running viewer: its window id and stderr (a file), killed when dropped.
struct Viewer<'a> {
    x: &'a Xvfb,
    child: Child,
    window: String,
    stderr: PathBuf,
}

impl<'a> Viewer<'a> {
    fn start(
        x: &'a Xvfb,
        dir: &Path,
        driver: Option<&str>,
        args: &[&str],
        title: &str,
    ) -> Viewer<'a> {
        let stderr = dir.join(format!("view-{}.log", args.len()));
        let mut c = x.cmd(env!("CARGO_BIN_EXE_litmus"));
        if let Some(d) = driver {
            c.env("VK_ICD_FILENAMES", d);
        }
        // RUST_LOG=info: the notes (a reload's latency, an explained pixel) on stderr.
        c.env("RUST_LOG", "litmus=info")
            .arg("--validate")
            .arg("view")
            .args(args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&stderr).unwrap());
        let child = c.spawn().expect("litmus view starts");
        let mut v = Viewer {
            x,
            child,
            window: String::new(),
            stderr,
        };
        let start = Instant::now();
        while v.window.is_empty() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "no window titled {title:?}: {}",
                v.log()
            );
            assert!(
                v.child.try_wait().unwrap().is_none(),
                "the viewer exited: {}",
                v.log()
            );
            let o = x
                .cmd("xdotool")
                .args(["search", "--name", &format!("^{}$", regex_escape(title))])
                .output()
                .unwrap();
            v.window = String::from_utf8_lossy(&o.stdout)
                .lines()
                .next()
                .unwrap_or("")
                .to_string();
            std::thread::sleep(Duration::from_millis(50));
        }
        v
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }

    /// The window's pixels.
    fn capture(&self) -> Rgba8 {
        let o = self
            .x
            .cmd("xwd")
            .args(["-id", &self.window, "-silent"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "xwd: {}\nthe viewer's stderr: {}",
            String::from_utf8_lossy(&o.stderr),
            self.log()
        );
        parse_xwd(&o.stdout)
    }

    /// Wait until the window shows `want` (within `limit`); how long it took.
    fn shows(&self, want: &Rgba8, limit: Duration, what: &str) -> Duration {
        let start = Instant::now();
        loop {
            let got = self.capture();
            if got == *want {
                return start.elapsed();
            }
            if start.elapsed() > limit {
                let differing = if (got.width, got.height) == (want.width, want.height) {
                    let n = common::pixels(&got)
                        .filter(|(x, y, c)| want.get(*x, *y)[..3] != c[..3])
                        .count();
                    format!("{n} pixels differ")
                } else {
                    format!(
                        "{}x{} instead of {}x{}",
                        got.width, got.height, want.width, want.height
                    )
                };
                panic!(
                    "{what}: the window does not show it after {limit:?} ({differing})\n{}",
                    self.log()
                );
            }
            std::thread::sleep(Duration::from_millis(30));
        }
    }

    fn key(&self, key: &str) {
        let o = self
            .x
            .cmd("xdotool")
            .args(["windowfocus", "--sync", &self.window, "key", key])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }

    fn xdotool(&self, args: &[&str]) {
        let o = self.x.cmd("xdotool").args(args).output().unwrap();
        assert!(
            o.status.success(),
            "xdotool {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }

    /// Esc, then the exit status and stderr.
    fn quit(mut self) -> (Option<i32>, String) {
        self.key("Escape");
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return (s.code(), self.log());
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "Esc did not close the viewer"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Viewer<'_> {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn regex_escape(s: &str) -> String {
    s.chars()
        .flat_map(|c| {
            if c.is_ascii_alphanumeric() || c == ' ' || c == '_' || c == '-' || c == ':' {
                vec![c]
            } else {
                vec!['\\', c]
            }
        })
        .collect()
}

/// An XWD image (ZPixmap, 24 or 32 bits a pixel) as RGBA8, alpha 255.
fn parse_xwd(d: &[u8]) -> Rgba8 {
    let word = |i: usize| u32::from_be_bytes(d[i * 4..i * 4 + 4].try_into().unwrap());
    let (header, width, height) = (word(0) as usize, word(4), word(5));
    let (byte_order, bpp, bpl) = (word(7), word(11) as usize, word(12) as usize);
    let (rmask, gmask, bmask) = (word(14), word(15), word(16));
    let colors = word(19) as usize;
    assert!(bpp == 32 || bpp == 24, "{bpp} bits a pixel");
    let data = &d[header + colors * 12..];
    let mut img = Rgba8::new(width, height);
    let channel = |p: u32, mask: u32| ((p & mask) >> mask.trailing_zeros()) as u8;
    for y in 0..height as usize {
        for x in 0..width as usize {
            let b = &data[y * bpl + x * (bpp / 8)..];
            let p = match byte_order {
                0 => u32::from_le_bytes([b[0], b[1], b[2], if bpp == 32 { b[3] } else { 0 }]),
                _ => u32::from_be_bytes([
                    if bpp == 32 { b[0] } else { 0 },
                    b[bpp / 8 - 3],
                    b[bpp / 8 - 2],
                    b[bpp / 8 - 1],
                ]),
            };
            img.put(
                x as u32,
                y as u32,
                [channel(p, rmask), channel(p, gmask), channel(p, bmask), 255],
            );
        }
    }
    img
}

/// `litmus render` of `args` (the same driver), read back with its alpha set to 255 as the
/// window's is.
fn rendered(dir: &Path, driver: Option<&str>, args: &[&str]) -> Rgba8 {
    let out = dir.join("expected.png");
    let mut c = crate::common::litmus();
    if let Some(d) = driver {
        c.env("VK_ICD_FILENAMES", d);
    }
    let o = c
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(&out)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    opaque(Rgba8::read_png(&out).unwrap())
}

fn opaque(mut img: Rgba8) -> Rgba8 {
    for p in img.pixels.chunks_exact_mut(4) {
        p[3] = 255;
    }
    img
}

const DRIVERS: [(&str, Option<&str>); 2] = [
    ("lavapipe", None),
    ("SwiftShader", Some(common::SWIFTSHADER_ICD)),
];

/// On each driver: the window's pixels are `litmus render`'s at the start and after a resize,
/// and Esc ends the viewer with exit 0 and nothing from the validation layer.
#[test]
fn the_window_shows_what_render_writes_on_both_drivers_and_after_a_resize() {
    let Some(x) = Xvfb::start() else { return };
    for (name, driver) in DRIVERS {
        if driver.is_some() && !common::require_swiftshader() {
            continue;
        }
        let dir = temp_dir(&format!("view-{name}"));
        let v = Viewer::start(
            &x,
            &dir,
            driver,
            &["--no-ui", "--size", "320x240"],
            "litmus: built-in scene",
        );
        let first = v.shows(
            &rendered(&dir, driver, &["--size", "320x240"]),
            Duration::from_secs(20),
            &format!("{name}: the first frame"),
        );
        eprintln!("{name}: first frame on screen after {first:?} (of polling)");
        v.xdotool(&["windowsize", &v.window, "200", "150"]);
        v.shows(
            &rendered(&dir, driver, &["--size", "200x150"]),
            Duration::from_secs(10),
            &format!("{name}: after the resize to 200x150"),
        );
        let (code, log) = v.quit();
        assert_eq!(code, Some(0), "{name}: {log}");
        assert!(!log.contains("validation"), "{name}: {log}");
    }
}

/// A scene file saved by rename (as editors save) shows within a second; a broken save keeps
/// the last good picture and names the file and line on stderr; the fixed save shows.
#[test]
fn saved_edits_show_broken_ones_keep_the_picture_and_fixed_ones_resume() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-reload");
    let scene = |diffuse: &str| {
        format!(
            "[image]\nwidth = 240\nheight = 180\n[[light]]\ntype = \"point\"\nposition = [1, 2, 3]\n[material.m]\ndiffuse = {diffuse}\n[[object]]\nmesh = {{ sphere = {{ stacks = 16, slices = 32 }} }}\nmaterial = \"m\"\n"
        )
    };
    let save = |text: &str| {
        // Written elsewhere, renamed over the file: what editors do.
        std::fs::write(dir.join(".s.toml.new"), text).unwrap();
        std::fs::rename(dir.join(".s.toml.new"), dir.join("s.toml")).unwrap();
    };
    save(&scene("[0.8, 0.2, 0.2]"));
    let v = Viewer::start(&x, &dir, None, &["--no-ui", "s.toml"], "litmus: s.toml");
    let red = rendered(&dir, None, &["s.toml"]);
    v.shows(&red, Duration::from_secs(20), "the first frame");

    std::fs::write(dir.join("green.toml"), scene("[0.2, 0.8, 0.2]")).unwrap();
    let green = rendered(&dir, None, &["green.toml"]);
    let saved = Instant::now();
    save(&scene("[0.2, 0.8, 0.2]"));
    let shown = v.shows(&green, Duration::from_secs(1), "the saved edit");
    eprintln!(
        "a saved edit on screen {:?} after the rename (xwd polling included)",
        shown + (Instant::now() - saved - shown)
    );

    save("[image\nwidth = 240\n");
    let start = Instant::now();
    while !v.log().contains("litmus: error: s.toml:1:") {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "no error reported: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        v.capture(),
        green,
        "a broken save keeps the last good picture"
    );
    v.shows(
        &green,
        Duration::from_secs(1),
        "the picture after the broken save",
    );

    save(&scene("[0.8, 0.2, 0.2]"));
    v.shows(&red, Duration::from_secs(1), "the fixed save");
    let (code, log) = v.quit();
    assert_eq!(code, Some(0), "{log}");
    let notes: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("reloaded s.toml"))
        .collect();
    assert_eq!(notes.len(), 2, "one note per good save: {log}");
    eprintln!("{}", notes.join("\n"));
}

/// The files a scene reads are watched too: an OBJ's MTL file saved with another color shows.
#[test]
fn a_saved_mtl_file_shows_too() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-mtl");
    std::fs::write(
        dir.join("s.toml"),
        "[image]\nwidth = 160\nheight = 120\n[lighting]\nglobal_ambient = [1, 1, 1]\n[[object]]\nmesh = \"m/quad.obj\"\n",
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("m")).unwrap();
    std::fs::write(
        dir.join("m/quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl q\nf 1 2 3 4\n",
    )
    .unwrap();
    let mtl = |ka: &str| {
        std::fs::write(
            dir.join("m/.quad.mtl.new"),
            format!("newmtl q\nKa {ka}\nKd 0 0 0\n"),
        )
        .unwrap();
        std::fs::rename(dir.join("m/.quad.mtl.new"), dir.join("m/quad.mtl")).unwrap();
    };
    mtl("0.2 0.4 0.6");
    let v = Viewer::start(&x, &dir, None, &["--no-ui", "s.toml"], "litmus: s.toml");
    v.shows(
        &rendered(&dir, None, &["s.toml"]),
        Duration::from_secs(20),
        "the first frame",
    );
    mtl("0.6 0.4 0.2");
    let after = rendered(&dir, None, &["s.toml"]);
    v.shows(&after, Duration::from_secs(1), "the saved MTL file");
    let (code, log) = v.quit();
    assert_eq!(code, Some(0), "{log}");
}

/// The shading keys re-render in that mode; a drag orbits the camera; `S` saves a scene file
/// whose `litmus render` is the saved PNG, which is what the window shows.
#[test]
fn keys_change_the_shading_a_drag_orbits_and_s_saves_a_reproducible_view() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-keys");
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    std::fs::copy(&default, dir.join("d.toml")).unwrap();
    let v = Viewer::start(
        &x,
        &dir,
        None,
        &["--no-ui", "--size", "320x240", "d.toml"],
        "litmus: d.toml",
    );
    v.shows(
        &rendered(&dir, None, &["d.toml", "--size", "320x240"]),
        Duration::from_secs(20),
        "phong",
    );
    for (key, mode) in [
        ("2", "gouraud"),
        ("1", "flat"),
        ("4", "unlit"),
        ("3", "phong"),
    ] {
        v.key(key);
        v.shows(
            &rendered(
                &dir,
                None,
                &["d.toml", "--size", "320x240", "--shading", mode],
            ),
            Duration::from_secs(5),
            &format!("key {key}: {mode}"),
        );
    }
    // T steps through the terms of the equation: the first after full is emissive; seven more
    // come back to full.
    v.key("t");
    v.shows(
        &rendered(
            &dir,
            None,
            &["d.toml", "--size", "320x240", "--term", "emissive"],
        ),
        Duration::from_secs(5),
        "T: the emissive term",
    );
    for _ in 0..7 {
        v.key("t");
    }
    v.shows(
        &rendered(&dir, None, &["d.toml", "--size", "320x240"]),
        Duration::from_secs(5),
        "T back to full",
    );
    // A drag of 50 pixels right turns the camera 20 degrees about its up vector.
    let before = v.capture();
    v.xdotool(&["mousemove", "--window", &v.window, "100", "120"]);
    v.xdotool(&["mousedown", "1"]);
    for step in 1..=5 {
        v.xdotool(&[
            "mousemove",
            "--window",
            &v.window,
            &(100 + step * 10).to_string(),
            "120",
        ]);
    }
    v.xdotool(&["mouseup", "1"]);
    let start = Instant::now();
    while v.capture() == before {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "the drag changed nothing"
        );
        std::thread::sleep(Duration::from_millis(30));
    }
    v.key("s");
    let (toml, png) = (dir.join("view-001.toml"), dir.join("view-001.png"));
    let start = Instant::now();
    while !png.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "S saved nothing: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(30));
    }
    let saved = std::fs::read_to_string(&toml).unwrap();
    let eye = |text: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.starts_with("eye = "))
            .expect("an eye");
        line[7..line.len() - 1]
            .split(", ")
            .map(|x| x.trim().parse().unwrap())
            .collect()
    };
    let (old, new) = (
        eye(&std::fs::read_to_string(&default).unwrap()),
        eye(&saved),
    );
    // The default eye (0, 2.6, 7.2) looks at (0, 0.5, 0): turned 20 degrees about +Y.
    let turned = (-20f64).to_radians();
    let want = [7.2 * turned.sin(), 2.6, 7.2 * turned.cos()];
    for k in 0..3 {
        assert!(
            (new[k] - want[k]).abs() < 1e-3,
            "eye {new:?}, expected {want:?} (from {old:?})"
        );
    }
    // litmus render of the saved file writes the saved PNG, byte for byte.
    let o = crate::common::litmus()
        .args(["render", "view-001.toml", "-o", "again.png"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("again.png")).unwrap(),
        std::fs::read(&png).unwrap()
    );
    v.shows(
        &opaque(Rgba8::read_png(&png).unwrap()),
        Duration::from_secs(2),
        "the saved view",
    );
    let (code, log) = v.quit();
    assert_eq!(code, Some(0), "{log}");
    assert!(
        log.contains("saved view-001.toml and view-001.png"),
        "{log}"
    );
}

/// With the UI the picture has panels over it; a click on the picture explains that pixel (the
/// model beside the device); F1 hides the UI and the window is the render.
#[test]
fn the_ui_is_drawn_over_the_picture_a_click_explains_a_pixel_and_f1_hides_it() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-ui");
    let v = Viewer::start(
        &x,
        &dir,
        None,
        &["--size", "480x320"],
        "litmus: built-in scene",
    );
    let plain = rendered(&dir, None, &["--size", "480x320"]);
    let start = Instant::now();
    loop {
        let got = v.capture();
        // The panel at the left is drawn over the picture (its left edge is not the
        // picture's), and right of the panel the picture is itself.
        let panel = (0..320)
            .filter(|y| got.get(5, *y) != plain.get(5, *y))
            .count();
        let picture = (300..480).all(|x| got.get(x, 300) == plain.get(x, 300));
        if panel > 200 && picture {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no UI drawn: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // A click on the picture explains that pixel (the model's value beside the device's).
    v.xdotool(&["mousemove", "--window", &v.window, "420", "280"]);
    let start = Instant::now();
    while !v.log().contains("explained pixel 420,280") {
        // egui learns where the pointer is from a frame drawn after it moved.
        v.xdotool(&["click", "1"]);
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no pixel explained: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let line = v
        .log()
        .lines()
        .find(|l| l.contains("explained pixel 420,280"))
        .unwrap()
        .to_string();
    let values: Vec<i32> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect();
    // 420, 280, then the model's RGBA and the device's.
    let (model, device) = (&values[2..6], &values[6..10]);
    assert_eq!(device, &plain.get(420, 280).map(i32::from)[..], "{line}");
    assert!(
        model.iter().zip(device).all(|(m, d)| (m - d).abs() <= 1),
        "{line}"
    );
    v.key("F1");
    v.shows(&plain, Duration::from_secs(5), "F1: the picture alone");
    v.key("F1");
    let start = Instant::now();
    while v.capture() == plain {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "F1 did not bring the UI back"
        );
        std::thread::sleep(Duration::from_millis(30));
    }
    let (code, log) = v.quit();
    assert_eq!(code, Some(0), "{log}");
}

/// `--frames N`: N frames rendered and presented back to back (each rendered while the one
/// before is presented, none read back), then one line: the frame-time distribution and where
/// the time goes; with the UI, under validation, on both drivers.
#[test]
fn frames_reports_the_distribution_and_where_the_time_goes() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-frames");
    for (name, driver) in DRIVERS {
        if driver.is_some() && !common::require_swiftshader() {
            continue;
        }
        let mut c = x.cmd(env!("CARGO_BIN_EXE_litmus"));
        if let Some(d) = driver {
            c.env("VK_ICD_FILENAMES", d);
        }
        let o = c
            .args(["--validate", "view", "--frames", "40", "--size", "320x240"])
            .current_dir(&*dir)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{name}: {err}");
        let line = err
            .lines()
            .find(|l| l.starts_with("litmus: note: 40 frames in "))
            .unwrap_or_else(|| panic!("no report: {err}"));
        let number_after = |key: &str| -> f64 {
            let at = line
                .find(key)
                .unwrap_or_else(|| panic!("no {key:?}: {line}"))
                + key.len();
            let digits: String = line[at..]
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            digits.parse().unwrap_or_else(|_| panic!("{key:?}: {line}"))
        };
        let (median, p95, p99) = (
            number_after("a frame "),
            number_after("p95 "),
            number_after("p99 "),
        );
        let (low, high) = (number_after("(range "), number_after(" to "));
        assert!(
            0.0 < low && low <= median && median <= p95 && p95 <= p99 && p99 <= high,
            "{line}"
        );
        let rate = number_after("s, ");
        assert!(rate > 0.0, "{line}");
        // Both drivers have timestamps: the device's share is measured, and less than a frame.
        let device = number_after("the device's render ");
        assert!(0.0 < device && device < high, "{line}");
        assert!(line.contains("the UI and presenting "), "{line}");
    }
}

#[test]
fn without_a_display_the_viewer_says_so_and_exits_1() {
    let o = crate::common::litmus()
        .arg("view")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("litmus: error: no display to open a window on")
            && err.contains("`litmus render` writes the same picture"),
        "{err}"
    );
}

/// `--shader`: the user's function draws the window and its file is watched like the scene: a
/// saved edit shows within a second, a compile error keeps the picture and names FILE:LINE on
/// stderr, the fix resumes; M shows the model's picture, then the difference of the two.
#[test]
fn a_users_shader_is_watched_and_m_cycles_yours_the_models_and_the_difference() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp_dir("view-shader");
    let student = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/grade/student.glsl"),
    )
    .unwrap();
    let no_specular = student.replace("(a + dif + spec)", "(a + dif)");
    let save = |text: &str| {
        std::fs::write(dir.join(".mine.glsl.new"), text).unwrap();
        std::fs::rename(dir.join(".mine.glsl.new"), dir.join("mine.glsl")).unwrap();
    };
    save(&no_specular);
    let size = ["--size", "240x180"];
    let v = Viewer::start(
        &x,
        &dir,
        None,
        &["--no-ui", "--size", "240x180", "--shader", "mine.glsl"],
        "litmus: built-in scene [mine.glsl: yours]",
    );
    let raw = |args: &[&str]| {
        let out = dir.join("raw.png");
        let o = crate::common::litmus()
            .arg("render")
            .args(size)
            .args(args)
            .arg("-o")
            .arg(&out)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        Rgba8::read_png(&out).unwrap()
    };
    let yours = raw(&["--shader", "mine.glsl"]);
    let model = raw(&[]);
    assert_ne!(yours, model, "no specular term: the highlight is missing");
    v.shows(
        &opaque(yours.clone()),
        Duration::from_secs(20),
        "your function's picture",
    );
    v.key("m");
    v.shows(
        &opaque(model.clone()),
        Duration::from_secs(5),
        "the model's picture",
    );
    v.key("m");
    let bg = litmus::scene::Scene::builtin_default()
        .image
        .background
        .map(litmus::pixels::unorm8);
    let coverage = litmus::metrics::Coverage::Background(bg);
    let heat = litmus::metrics::heatmap(&yours, &model, &coverage).unwrap();
    v.shows(&opaque(heat), Duration::from_secs(5), "the difference");
    v.key("m");
    v.shows(&opaque(yours), Duration::from_secs(5), "yours again");
    // S saves the view; its note names --shader, and that command draws the saved PNG.
    v.key("s");
    let start = Instant::now();
    while !v.log().contains("saved view-001.toml") {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no save: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        v.log()
            .contains("`litmus render view-001.toml --shader mine.glsl` draws the same PNG"),
        "{}",
        v.log()
    );
    let o = crate::common::litmus()
        .args([
            "render",
            "view-001.toml",
            "--shader",
            "mine.glsl",
            "-o",
            "again.png",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("again.png")).unwrap(),
        std::fs::read(dir.join("view-001.png")).unwrap(),
        "the saved PNG is what the note's command draws"
    );

    // The fixed function, saved: on screen within a second.
    std::fs::write(dir.join("fixed.glsl"), &student).unwrap();
    let fixed = opaque(raw(&["--shader", "fixed.glsl"]));
    save(&student);
    v.shows(&fixed, Duration::from_secs(1), "the saved edit");
    // A compile error keeps the picture and says where.
    save(&student.replace(
        "float nl = max(dot(n, l), 0.0);",
        "float nl = max(dot(n, l), 0.0)",
    ));
    let start = Instant::now();
    while !v.log().contains("litmus: error: mine.glsl:") {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "no error: {}",
            v.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        v.capture(),
        fixed,
        "a broken save keeps the last good picture"
    );
    save(&no_specular);
    v.shows(
        &opaque(raw(&["--shader", "mine.glsl"])),
        Duration::from_secs(1),
        "the fixed save",
    );
    let (code, log) = v.quit();
    assert_eq!(code, Some(0), "{log}");
    assert!(!log.contains("validation"), "{log}");
    let notes: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("reloaded mine.glsl"))
        .collect();
    assert_eq!(notes.len(), 2, "one note per good save: {log}");
    eprintln!("{}", notes.join("\n"));
}
