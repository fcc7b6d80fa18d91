//! `litmus check --depth`: the device's depth buffer against the model's, bit for bit. An image
//! shows depth only where two surfaces meet, so the images of both backends could agree while
//! the depths a tie turns on did not (the lavapipe profile's last model gaps were that); here
//! every pixel's 32-bit depth is compared, on both drivers, for geometry inside the view, cut by
//! the image borders and by the near plane, and at the far plane.

use std::path::{Path, PathBuf};

use crate::common::{self, litmus_in as litmus, text};

const SS: &str = common::SWIFTSHADER_ICD;

fn scenes() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<PathBuf> = ["tests/depth", "tests/far_plane"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// `check --depth --json` of `scene` (None: the built-in scene) on `device`: the exit code and
/// the depth agreement.
fn depth_check(dir: &Path, device: &[&str], scene: Option<&Path>) -> (i32, serde_json::Value) {
    let mut args = device.to_vec();
    args.extend(["check", "--depth", "--json"]);
    let s = scene.map(|p| p.to_str().unwrap().to_string());
    if let Some(s) = &s {
        args.push(s);
    }
    let o = litmus(dir, &args);
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {}", text(&o)));
    (o.status.code().unwrap(), v["depth"].clone())
}

#[test]
fn depth_buffers_are_identical_to_the_bit_on_both_drivers() {
    let dir = common::temp_dir("depth");
    let mut devices = vec![vec!["--device", "llvmpipe"]];
    if common::require_swiftshader() {
        devices.push(vec!["--driver-file", SS, "--device", "SwiftShader"]);
    }
    let mut scenes: Vec<Option<PathBuf>> = scenes().into_iter().map(Some).collect();
    scenes.push(None);
    assert_eq!(scenes.len(), 8, "{scenes:?}");
    for device in &devices {
        let mut total = 0;
        for scene in &scenes {
            let (code, d) = depth_check(&dir, device, scene.as_deref());
            let what = format!("{device:?} {scene:?}: {d}");
            assert_eq!(code, 0, "{what}");
            let written = d["written"].as_u64().unwrap();
            // The zero-area triangle's 1x1 image: SwiftShader draws its pixel (at depth 0.0),
            // lavapipe culls the triangle.
            if scene
                .as_ref()
                .is_some_and(|p| p.ends_with("zero_area_clipped_swiftshader.toml"))
            {
                let swiftshader = device.contains(&"SwiftShader");
                assert_eq!(written, u64::from(swiftshader), "{what}");
            } else {
                assert!(written > 100, "{what}");
            }
            assert_eq!(d["identical"].as_u64().unwrap(), written, "{what}");
            assert_eq!(d["max_ulps"], 0, "{what}");
            assert!(d["worst"].is_null(), "{what}");
            total += written;
        }
        // The built-in scene alone writes 209,340 pixels on lavapipe.
        assert!(total > 260_000, "{device:?}: {total}");
    }
    // The text form, and the picture: all gray, darker where nothing was drawn.
    let torus = &scenes[0].clone().unwrap();
    assert!(torus.ends_with("border_fold_torus.toml"));
    let o = litmus(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "check",
            torus.to_str().unwrap(),
            "--depth-diff",
            "heat.png",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("depth: 10392 of 10392 pixels written identical to the bit"),
        "{}",
        text(&o)
    );
    let heat = litmus::pixels::Rgba8::read_png(&dir.join("heat.png")).unwrap();
    let (mut drawn, mut empty) = (0, 0);
    for p in heat.pixels.chunks(4) {
        match p {
            [120, 120, 120, 255] => drawn += 1,
            [40, 40, 40, 255] => empty += 1,
            other => panic!("a pixel that differs: {other:?}"),
        }
    }
    assert_eq!((drawn, drawn + empty), (10392, 302 * 231));
}

/// A device whose depth is off fails `check --depth` under the exact profile, with the count
/// and the picture saying where: the subpixel mutant (every vertex a third of a pixel to the
/// right) moves every depth plane.
#[test]
fn a_depth_that_differs_fails_and_is_shown() {
    // The mutants exist in debug builds (the ones tests run).
    if !cfg!(debug_assertions) {
        return;
    }
    let dir = common::temp_dir("depth-mutant");
    let scene = scenes()
        .into_iter()
        .find(|p| p.ends_with("near_plane_floor.toml"))
        .unwrap();
    let o = common::litmus_mutant(
        &dir,
        "subpixel_offset",
        &[
            "--device",
            "llvmpipe",
            "check",
            scene.to_str().unwrap(),
            "--tolerance",
            "255",
            "--depth-diff",
            "heat.png",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("the depth buffers differ: "), "{said}");
    assert!(said.contains("--depth-diff HEAT.png shows where"), "{said}");
    let heat = litmus::pixels::Rgba8::read_png(&dir.join("heat.png")).unwrap();
    let colored = heat
        .pixels
        .chunks(4)
        .filter(|p| p[0] != p[1] || p[1] != p[2])
        .count();
    assert!(colored > 1000, "{colored} pixels differ in the picture");
    // The same scene without the mutant: identical.
    let (code, d) = depth_check(&dir, &["--device", "llvmpipe"], Some(&scene));
    assert_eq!(code, 0, "{d}");
    assert_eq!(d["identical"], d["written"], "{d}");
}

#[test]
fn depth_with_two_devices_is_refused() {
    let dir = common::temp_dir("depth-args");
    let o = litmus(
        &dir,
        &[
            "--device", "llvmpipe", "--device", "llvmpipe", "check", "--depth",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--depth compares a device's depth with the model's"),
        "{}",
        text(&o)
    );
    let o = litmus(&dir, &["check", "--depth-diff", "no/such/folder/heat.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--depth-diff"), "{}", text(&o));
}
