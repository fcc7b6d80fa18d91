//! `litmus dump` as a user runs it: names, manifest, resume after a kill, sweeps and orbits
//! against single renders, ranges and shards, depth, errors.

use crate::common;

use crate::common::{litmus_in as litmus, text};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::temp_dir;

const SCENE: &str = "[image]
width = 96
height = 72
[camera]
eye = [0, 1, 5]
[[light]]
type = \"point\"
position = [2, 2, 3]
[material.m]
specular = [0.8, 0.8, 0.8]
shininess = 20
[[object]]
mesh = { sphere = { stacks = 12, slices = 24 } }
material = \"m\"
[[object]]
mesh = { cube = {} }
material = \"m\"
translate = [1.6, 0, 0]
scale = 0.5
";

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// frames.csv and the folder agree: every row's file exists with the row's hash, and (unless the
/// dump was killed, which may leave a file renamed into place before its row was appended; a
/// resume renders it again) every frame file on disk has a row. Returns the number of rows.
fn journal_matches_files(out: &Path, killed: bool) -> usize {
    let manifest = std::fs::read_to_string(out.join("frames.csv")).unwrap_or_default();
    assert!(
        killed || manifest.is_empty() || manifest.ends_with('\n'),
        "frames.csv ends in a partial row"
    );
    // Complete rows only (a kill may cut the last one; a resume ignores it).
    let complete = &manifest[..manifest.rfind('\n').map_or(0, |i| i + 1)];
    let rows: Vec<&str> = complete.lines().skip(1).collect();
    for row in &rows {
        let f: Vec<&str> = row.split(',').collect();
        let bytes = std::fs::read(out.join(f[1]))
            .unwrap_or_else(|e| panic!("frames.csv lists {} but: {e}", f[1]));
        assert_eq!(
            f[2],
            litmus::dump::sha256_hex(&bytes),
            "{} does not hash to its row",
            f[1]
        );
    }
    for n in files(out) {
        if n.starts_with("frame_") && !killed {
            assert!(
                rows.iter().any(|r| r.split(',').nth(1) == Some(n.as_str())),
                "{n} is on disk but not in frames.csv"
            );
        }
    }
    rows.len()
}

fn setup(tag: &str) -> crate::common::TempDir {
    let dir = temp_dir(tag);
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    dir
}

fn same_dirs(a: &Path, b: &Path) {
    assert_eq!(files(a), files(b));
    for f in files(a) {
        assert!(
            std::fs::read(a.join(&f)).unwrap() == std::fs::read(b.join(&f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn frames_are_named_by_the_count_and_listed_in_the_manifest() {
    let dir = setup("names");
    let o = litmus(
        &dir,
        &[
            "dump", "s.toml", "--frames", "12", "--orbit", "90", "--out", "out",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let mut expected: Vec<String> = (0..12).map(|i| format!("frame_{i:02}.png")).collect();
    expected.push("frames.csv".into());
    expected.push("dump.json".into());
    expected.push("SHA256SUMS".into());
    expected.sort();
    assert_eq!(files(&dir.join("out")), expected);
    let manifest = std::fs::read_to_string(dir.join("out/frames.csv")).unwrap();
    let lines: Vec<&str> = manifest.lines().collect();
    assert_eq!(lines[0], "index,file,sha256,camera_orbit_degrees");
    assert_eq!(lines.len(), 13);
    assert!(lines[1].starts_with("0,frame_00.png,") && lines[1].ends_with(",0"));
    assert!(lines[12].starts_with("11,frame_11.png,") && lines[12].ends_with(",90"));
    // The hash column is the file's SHA-256, and SHA256SUMS lists them so coreutils' sha256sum
    // checks the folder (and notices a changed frame).
    let hash = lines[5].split(',').nth(2).unwrap();
    let sums = std::fs::read_to_string(dir.join("out/SHA256SUMS")).unwrap();
    assert_eq!(sums.lines().count(), 12);
    assert!(sums.contains(&format!("{hash}  frame_04.png\n")), "{sums}");
    let check = |what: &str| {
        Command::new("sha256sum")
            .args(["-c", "--quiet", "SHA256SUMS"])
            .current_dir(dir.join("out"))
            .output()
            .unwrap_or_else(|e| panic!("sha256sum ({what}): {e}"))
    };
    assert!(check("as written").status.success());
    let frame = std::fs::read(dir.join("out/frame_04.png")).unwrap();
    std::fs::write(dir.join("out/frame_04.png"), &frame[..frame.len() - 1]).unwrap();
    let o2 = check("one frame cut short");
    assert!(!o2.status.success());
    assert!(String::from_utf8_lossy(&o2.stdout).contains("frame_04.png: FAILED"));
    std::fs::write(dir.join("out/frame_04.png"), &frame).unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("12 frames written"));
    // 100 frames: three digits.
    let o = litmus(
        &dir,
        &[
            "dump", "s.toml", "--frames", "100", "--range", "98..100", "--out", "wide", "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        files(&dir.join("wide")),
        [
            "SHA256SUMS",
            "dump.json",
            "frame_098.png",
            "frame_099.png",
            "frames.csv"
        ]
    );
    assert_eq!(o.stdout.len(), 0, "--quiet prints nothing");
}

#[test]
fn a_killed_dump_resumes_to_exactly_the_uninterrupted_result() {
    let dir = setup("resume");
    let args = |out: &str| {
        vec![
            "dump".to_string(),
            "s.toml".into(),
            "--frames".into(),
            "60".into(),
            "--orbit".into(),
            "180".into(),
            "--sweep".into(),
            "material.m.shininess=1:128".into(),
            "--depth".into(),
            "--out".into(),
            out.into(),
        ]
    };
    let o = litmus(
        &dir,
        &args("whole").iter().map(String::as_str).collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", text(&o));
    // Kill a second run part-way, twice, then resume.
    for attempt in 0..2 {
        let mut child = crate::common::litmus()
            .args(args("part"))
            .args(if attempt > 0 {
                vec!["--resume"]
            } else {
                vec![]
            })
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Kill once the journal holds 10 (then 30) complete rows: a point in the run that
        // does not depend on how fast this machine is.
        let want = 10 + 20 * attempt;
        let start = Instant::now();
        loop {
            let rows = std::fs::read_to_string(dir.join("part/frames.csv"))
                .map(|t| t.matches('\n').count().saturating_sub(1))
                .unwrap_or(0);
            if rows >= want {
                break;
            }
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the dump ended ({status}) before {want} frames were journaled");
            }
            assert!(
                start.elapsed() < Duration::from_secs(300),
                "no {want} journaled frames within 300 s"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let rows = journal_matches_files(&dir.join("part"), true);
        assert!(
            rows >= want && rows < 60,
            "killed after {want} rows: {rows} in the journal"
        );
    }
    let mut a = args("part");
    a.push("--resume".into());
    let o = litmus(&dir, &a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("already complete, skipped"),
        "{}",
        text(&o)
    );
    same_dirs(&dir.join("whole"), &dir.join("part"));
}

/// Frames are written without a sync each (the journal is synced at checkpoints): after a
/// power cut a journaled file may be empty or hold old data. `--resume` checks every journaled
/// file's hash and renders such frames again.
#[test]
fn resume_renders_again_journaled_frames_whose_files_a_power_cut_spoiled() {
    let dir = setup("powercut");
    fn args(out: &str) -> Vec<&str> {
        vec![
            "dump", "s.toml", "--frames", "6", "--orbit", "90", "--depth", "--out", out,
        ]
    }
    let o = litmus(&dir, &args("whole"));
    assert!(o.status.success(), "{}", text(&o));
    let o = litmus(&dir, &args("cut"));
    assert!(o.status.success(), "{}", text(&o));
    // What a power cut can leave: a renamed file with no data, one with another frame's bytes,
    // and a depth file cut short.
    let cut = dir.join("cut");
    std::fs::write(cut.join("frame_1.png"), b"").unwrap();
    std::fs::copy(cut.join("frame_0.png"), cut.join("frame_3.png")).unwrap();
    let d = std::fs::read(cut.join("depth_4.png")).unwrap();
    std::fs::write(cut.join("depth_4.png"), &d[..d.len() / 2]).unwrap();
    let mut a = args("cut");
    a.push("--resume");
    let o = litmus(&dir, &a);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("3 already complete, skipped"),
        "{}",
        text(&o)
    );
    same_dirs(&dir.join("whole"), &cut);
}

#[test]
fn sweep_endpoints_and_orbit_start_equal_single_renders() {
    let dir = setup("sweep");
    let o = litmus(
        &dir,
        &[
            "dump",
            "s.toml",
            "--frames",
            "5",
            "--sweep",
            "material.m.shininess=1:128",
            "--sweep",
            "object.1.rotate.1=0:90",
            "--out",
            "sw",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    for (frame, shininess, rotate) in [("frame_0.png", "1", "0"), ("frame_4.png", "128", "90")] {
        let scene = SCENE
            .replace("shininess = 20", &format!("shininess = {shininess}"))
            .replace(
                "scale = 0.5",
                &format!("scale = 0.5\nrotate = [0, {rotate}, 0]"),
            );
        std::fs::write(dir.join("single.toml"), scene).unwrap();
        let o = litmus(&dir, &["render", "single.toml", "-o", "single.png"]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(
            std::fs::read(dir.join("sw").join(frame)).unwrap()
                == std::fs::read(dir.join("single.png")).unwrap(),
            "{frame}"
        );
    }
    let manifest = std::fs::read_to_string(dir.join("sw/frames.csv")).unwrap();
    assert!(manifest.starts_with("index,file,sha256,material.m.shininess,object.1.rotate.1\n"));
    assert!(manifest.contains(",64.5,45\n"), "{manifest}");
    let o = litmus(
        &dir,
        &[
            "dump", "s.toml", "--frames", "3", "--orbit", "120", "--out", "orbit",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let o = litmus(&dir, &["render", "s.toml", "-o", "plain.png"]);
    assert!(o.status.success());
    assert!(
        std::fs::read(dir.join("orbit/frame_0.png")).unwrap()
            == std::fs::read(dir.join("plain.png")).unwrap()
    );
    assert!(
        std::fs::read(dir.join("orbit/frame_1.png")).unwrap()
            != std::fs::read(dir.join("plain.png")).unwrap()
    );
    // --size and --shading as render has them: the first frame is that render.
    let o = litmus(
        &dir,
        &[
            "dump",
            "s.toml",
            "--frames",
            "2",
            "--orbit",
            "90",
            "--size",
            "40x30",
            "--shading",
            "flat",
            "--out",
            "small",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let o = litmus(
        &dir,
        &[
            "render",
            "s.toml",
            "--size",
            "40x30",
            "--shading",
            "flat",
            "-o",
            "small.png",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let first = std::fs::read(dir.join("small/frame_0.png")).unwrap();
    assert!(first == std::fs::read(dir.join("small.png")).unwrap());
    assert_eq!(
        &first[16..24],
        &[0, 0, 0, 40, 0, 0, 0, 30],
        "IHDR width, height"
    );
}

#[test]
fn ranges_and_shards_together_equal_the_whole() {
    let dir = setup("pieces");
    let run = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "dump",
            "s.toml",
            "--frames",
            "10",
            "--light-orbit",
            "0:180",
            "--backend",
            "cpu",
            "--out",
            out,
        ];
        a.extend(extra);
        let o = litmus(&dir, &a);
        assert!(o.status.success(), "{}", text(&o));
    };
    run("whole", &[]);
    run("all", &["--range", "0..4"]);
    run("b", &["--range", "4..10"]);
    for k in 1..=3 {
        run(&format!("s{k}"), &["--shard", &format!("{k}/3")]);
    }
    let whole_rows: Vec<String> = std::fs::read_to_string(dir.join("whole/frames.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    for pieces in [vec!["all", "b"], vec!["s1", "s2", "s3"]] {
        let mut rows = vec![whole_rows[0].clone()];
        for p in &pieces {
            let text = std::fs::read_to_string(dir.join(p).join("frames.csv")).unwrap();
            let mut lines = text.lines();
            assert_eq!(lines.next(), Some(whole_rows[0].as_str()));
            rows.extend(lines.map(String::from));
            for f in files(&dir.join(p))
                .into_iter()
                .filter(|f| f.ends_with(".png"))
            {
                assert!(
                    std::fs::read(dir.join(p).join(&f)).unwrap()
                        == std::fs::read(dir.join("whole").join(&f)).unwrap(),
                    "{p}/{f}"
                );
            }
        }
        rows[1..].sort_by_key(|r| r.split(',').next().unwrap().parse::<u64>().unwrap());
        assert_eq!(rows, whole_rows, "{pieces:?}");
    }
    // `dump merge` joins the parts into the whole dump's folder, byte for byte; the shards
    // from nested folders (CI artifacts), started as a Slurm array starts them (--shard auto).
    for k in 0..3u64 {
        let id = (k + 4).to_string();
        let o = crate::common::litmus()
            .args(["dump", "s.toml", "--frames", "10", "--light-orbit", "0:180"])
            .args(["--backend", "cpu", "--shard", "auto", "--quiet", "--out"])
            .arg(format!("arts/task-{id}/frames"))
            .env("SLURM_ARRAY_JOB_ID", "9")
            .env("SLURM_ARRAY_TASK_ID", &id)
            .env("SLURM_ARRAY_TASK_MIN", "4")
            .env("SLURM_ARRAY_TASK_MAX", "6")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        same_dirs(
            &dir.join(format!("arts/task-{id}/frames")),
            &dir.join(format!("s{}", k + 1)),
        );
    }
    let o = litmus(&dir, &["dump", "merge", "m1", "all", "b"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "m1: 10 frames merged from 2 parts\n"
    );
    same_dirs(&dir.join("m1"), &dir.join("whole"));
    let o = litmus(&dir, &["dump", "merge", "m2", "arts", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON alone");
    assert_eq!(
        (v["frames"].as_u64(), v["parts"].as_u64()),
        (Some(10), Some(3))
    );
    same_dirs(&dir.join("m2"), &dir.join("whole"));
    // Refused, OUT not made: a frame in no part; parts of different dumps; a part's frame spoilt.
    let o = litmus(&dir, &["dump", "merge", "r1", "s1", "s3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("3 of 10 frames are in no part (frames 1, 4, 7)"),
        "{}",
        text(&o)
    );
    run("other", &["--shard", "2/3", "--orbit", "10"]);
    let o = litmus(&dir, &["dump", "merge", "r2", "s1", "other", "s3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("are parts of different dumps: the animation"),
        "{}",
        text(&o)
    );
    std::fs::write(dir.join("s2/frame_04.png"), b"not a png").unwrap();
    let o = litmus(&dir, &["dump", "merge", "r3", "s1", "s2", "s3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("1 of its 3 frames are missing or do not match"),
        "{}",
        text(&o)
    );
    for r in ["r1", "r2", "r3"] {
        assert!(!dir.join(r).exists(), "{r}");
    }
    assert_eq!(
        files(&dir.join("s2")),
        [
            "SHA256SUMS",
            "dump.json",
            "frame_01.png",
            "frame_04.png",
            "frame_07.png",
            "frames.csv"
        ]
    );
}

#[test]
fn depth_frames_hold_the_depth_buffer() {
    let dir = temp_dir("depth");
    // Orthographic: depth is linear, (distance - near) / (far - near).
    std::fs::write(
        dir.join("q.toml"),
        "[image]\nwidth = 32\nheight = 32\n[camera]\northo_height = 4.0\nnear = 1.0\nfar = 9.0\n[[object]]\nmesh = { plane = { divisions = 1 } }\nrotate = [90, 0, 0]\n",
    )
    .unwrap();
    for backend in ["gpu", "cpu"] {
        let out = format!("d_{backend}");
        let o = litmus(
            &dir,
            &[
                "dump",
                "q.toml",
                "--frames",
                "1",
                "--depth",
                "--backend",
                backend,
                "--out",
                &out,
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        let (width, depth) = gray16(&dir.join(&out).join("depth_0.png"));
        let at = |x: usize, y: usize| depth[y * width + x];
        // Eye at z = 5, the quad at z = 0: (5 - 1) / 8 = 0.5.
        assert!(
            (at(16, 16) as i32 - 32768).abs() <= 1,
            "{backend}: {}",
            at(16, 16)
        );
        assert_eq!(
            at(0, 0),
            65535,
            "{backend}: the background is the far plane"
        );
    }
}

#[test]
fn bad_input_exits_2_and_writes_no_frame() {
    let dir = setup("bad");
    for (args, expect) in [
        (
            vec!["--frames", "4", "--sweep", "material.x.shininess=1:2"],
            "no material named `x`",
        ),
        (
            vec!["--frames", "4", "--sweep", "material.m.shininess=1:500"],
            "expected a number in 0..=128",
        ),
        (
            vec!["--frames", "4", "--range", "3..9"],
            "--range 3..9: expected A..B with A < B <= 4",
        ),
        (
            vec!["--frames", "4", "--light-orbit", "5:90"],
            "light 5: the scene has 1 lights",
        ),
        (vec!["--frames", "4", "--shard", "0/2"], "expected K/N"),
        (vec![], "--frames: give the number of frames"),
    ] {
        let mut a = vec!["dump", "s.toml", "--out", "out"];
        a.extend(&args);
        let o = litmus(&dir, &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(expect), "{args:?}: {}", text(&o));
        let written = std::fs::read_dir(dir.join("out"))
            .map(|d| {
                d.flatten()
                    .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
                    .count()
            })
            .unwrap_or(0);
        assert_eq!(written, 0, "{args:?} wrote frames");
    }
    std::fs::write(dir.join("file"), "x").unwrap();
    let o = litmus(&dir, &["dump", "s.toml", "--frames", "2", "--out", "file"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("exists and is not a directory"));
}

#[test]
fn exr_frames_hold_the_unclamped_lighting_model() {
    let dir = temp_dir("exr");
    // A quad facing the camera, lit by ambient, emission and a light together: above 1 in red.
    let scene = "[image]\nwidth = 32\nheight = 32\n[camera]\northo_height = 4.0\n[lighting]\nglobal_ambient = [0.5, 0.5, 0.5]\n\
        [[light]]\ndirection = [0.0, -0.6, -0.8]\ndiffuse = [1.0, 1.0, 1.0]\n\
        [material.m]\nambient = [1.0, 1.0, 1.0]\ndiffuse = [0.9, 0.8, 0.7]\nemission = [0.25, 0.0, 0.0]\n\
        [[object]]\nmesh = { plane = { divisions = 2 } }\nmaterial = \"m\"\nrotate = [90, 0, 0]\n";
    std::fs::write(dir.join("bright.toml"), scene).unwrap();
    // The closed form, independent of litmus's model: emission + global ambient * ambient +
    // n.l * diffuse, with n.l = 0.8 (l = (0, 0.6, 0.8), n = +Z) and no specular material:
    // red 0.25 + 0.5 + 0.8 * 0.9 = 1.47, green 0.5 + 0.8 * 0.8 = 1.14, blue 0.5 + 0.8 * 0.7 = 1.06.
    let expected = [1.47f32, 1.14, 1.06];
    for backend in ["gpu", "cpu"] {
        let out = format!("e_{backend}");
        let o = litmus(
            &dir,
            &[
                "dump",
                "bright.toml",
                "--frames",
                "1",
                "--format",
                "exr",
                "--depth",
                "--backend",
                backend,
                "--out",
                &out,
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(
            files(&dir.join(&out)),
            [
                "SHA256SUMS",
                "depth_0.exr",
                "dump.json",
                "frame_0.exr",
                "frames.csv"
            ]
        );
        let img = exr::prelude::read_first_rgba_layer_from_file(
            dir.join(&out).join("frame_0.exr"),
            |size, _| (size.0, vec![[0.0f32; 4]; size.0 * size.1]),
            |(w, px): &mut (usize, Vec<[f32; 4]>),
             p: exr::prelude::Vec2<usize>,
             (r, g, b, a): (f32, f32, f32, f32)| px[p.1 * *w + p.0] = [r, g, b, a],
        )
        .unwrap();
        let (w, pixels) = &img.layer_data.channel_data.pixels;
        let px = pixels[16 * w + 16];
        for k in 0..3 {
            assert!(
                (px[k] - expected[k]).abs() < 1e-4,
                "{backend} channel {k}: {} vs {}",
                px[k],
                expected[k]
            );
        }
        assert_eq!(px[3], 1.0);
        // Depth: one float channel, Z.
        let d = exr::prelude::read_first_flat_layer_from_file(dir.join(&out).join("depth_0.exr"))
            .unwrap();
        let channels = &d.layer_data.channel_data.list;
        assert_eq!(channels.len(), 1, "one channel");
        assert_eq!(channels[0].name.to_string(), "Z");
        let exr::prelude::FlatSamples::F32(z) = &channels[0].sample_data else {
            panic!("depth is not f32");
        };
        let width = d.layer_data.size.width();
        // Eye at z = 5, near 0.1, far 100: (5 - 0.1) / 99.9.
        let at = z[16 * width + 16];
        assert!((at - 4.9 / 99.9).abs() < 1e-5, "{backend}: depth {at}");
    }
}

#[test]
fn a_full_disk_stops_the_dump_with_complete_frames_only() {
    let dir = setup("full");
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    // A 300 KiB file system: mounting a tmpfs needs root (CI runs as root).
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=300k", "tmpfs"])
        .arg(&small)
        .output();
    let why = match &mounted {
        Ok(o) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
        Err(e) => e.to_string(),
    };
    if !common::require(
        mounted.as_ref().is_ok_and(|o| o.status.success()),
        "a small tmpfs for the disk-full test",
        &format!("run the tests as root, which may mount a tmpfs (mount said: {why})"),
    ) {
        return;
    }
    let o = litmus(&dir, &["dump", "--frames", "20", "--out", "small/frames"]);
    let out = small.join("frames");
    let names = files(&out);
    let manifest = std::fs::read_to_string(out.join("frames.csv")).unwrap_or_default();
    let frames: Vec<Vec<u8>> = names
        .iter()
        .filter(|n| n.starts_with("frame_"))
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect();
    let journal = std::panic::catch_unwind(|| journal_matches_files(&out, false));
    let _ = Command::new("umount").arg(&small).status();
    let rows = journal.unwrap_or_else(|e| std::panic::resume_unwind(e));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("No space left on device"), "{}", text(&o));
    assert!(
        names.iter().all(|n| !n.ends_with(".tmp")),
        "a temporary file was left: {names:?}"
    );
    assert!(!frames.is_empty() && frames.len() < 20, "{names:?}");
    assert_eq!(
        rows,
        frames.len(),
        "a row for every frame and a frame for every row"
    );
    for (n, bytes) in names
        .iter()
        .filter(|n| n.starts_with("frame_"))
        .zip(&frames)
    {
        assert!(
            manifest.contains(n.as_str()),
            "{n} is on disk but not in frames.csv"
        );
        assert!(
            litmus::pixels::decode_png(bytes).is_ok(),
            "{n} is not a complete PNG"
        );
    }
}

/// A 16-bit greyscale PNG's width and samples, read with the png crate itself.
fn gray16(path: &Path) -> (usize, Vec<u16>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen),
        "{}",
        path.display()
    );
    let samples = buf[..info.buffer_size()]
        .chunks_exact(2)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))
        .collect();
    (info.width as usize, samples)
}

/// A folder holding a dump is not mixed into silently: a new dump is refused unless it resumes
/// (same fingerprint) or `--force` replaces it; a resume after the scene changed is refused and
/// names what changed, and `--force` then renders every frame again.
#[test]
fn a_dump_never_mixes_with_another_runs_frames() {
    let dir = setup("fingerprint");
    let dump = |extra: &[&str]| {
        let mut a = vec![
            "dump", "s.toml", "--frames", "6", "--orbit", "90", "--out", "f",
        ];
        a.extend(extra);
        litmus(&dir, &a)
    };
    let o = dump(&[]);
    assert!(o.status.success(), "{}", text(&o));
    let red = std::fs::read(dir.join("f/frame_0.png")).unwrap();
    // A stranger's file in the folder stays whatever happens.
    std::fs::write(dir.join("f/notes.txt"), "mine").unwrap();
    let o = dump(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("holds another dump")
            && text(&o).contains("--resume")
            && text(&o).contains("--force"),
        "{}",
        text(&o)
    );
    // The same scene resumes: every frame is complete already.
    let o = dump(&["--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("6 already complete"), "{}", text(&o));
    // Another diffuse color: the resume is refused, naming the scene.
    let scene = SCENE.replace("[material.m]", "[material.m]\ndiffuse = [0.1, 0.8, 0.1]");
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    let o = dump(&["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("were made from something else: the scene, the materials"),
        "{}",
        text(&o)
    );
    assert_eq!(
        std::fs::read(dir.join("f/frame_0.png")).unwrap(),
        red,
        "nothing touched"
    );
    // Other options are named with both values.
    let o = litmus(
        &dir,
        &[
            "dump", "s.toml", "--frames", "6", "--orbit", "90", "--out", "f", "--resume", "--depth",
        ],
    );
    assert!(
        text(&o)
            .contains("the options (6 frames, png, Gpu then, 6 frames, png with depth, Gpu now)"),
        "{}",
        text(&o)
    );
    let o = dump(&["--force"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_ne!(
        std::fs::read(dir.join("f/frame_0.png")).unwrap(),
        red,
        "rendered again, green"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("f/notes.txt")).unwrap(),
        "mine"
    );
    journal_matches_files(&dir.join("f"), false);
}

/// A whole turn loops by default: the last frame is a step before the first, not the first again;
/// `--loop never` ends on the end state.
#[test]
fn a_full_orbit_loops_without_repeating_its_first_frame() {
    let dir = setup("loop");
    let degrees = |extra: &[&str], out: &str| -> Vec<String> {
        let mut a = vec![
            "dump", "s.toml", "--frames", "4", "--orbit", "360", "--out", out,
        ];
        a.extend(extra);
        let o = litmus(&dir, &a);
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read_to_string(dir.join(out).join("frames.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap().to_string())
            .collect()
    };
    assert_eq!(degrees(&[], "auto"), ["0", "90", "180", "270"]);
    assert_eq!(
        degrees(&["--loop", "never"], "never"),
        ["0", "120", "240", "360"]
    );
    assert_ne!(
        std::fs::read(dir.join("auto/frame_3.png")).unwrap(),
        std::fs::read(dir.join("auto/frame_0.png")).unwrap()
    );
    // A quarter turn is not a loop unless asked.
    let mut a = vec![
        "dump", "s.toml", "--frames", "4", "--orbit", "90", "--out", "q", "--loop", "always",
    ];
    let o = litmus(&dir, &a);
    assert!(o.status.success(), "{}", text(&o));
    a.clear();
    let last = std::fs::read_to_string(dir.join("q/frames.csv")).unwrap();
    assert!(last.trim_end().ends_with(",67.5"), "{last}");
}
