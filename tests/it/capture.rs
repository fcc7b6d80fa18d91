//! RenderDoc captures: `litmus render --capture` under the validation layer, then the capture
//! opened with RenderDoc's own replay module (tests/capture/inspect.py), which must find the
//! draws, the pipeline and the descriptor sets litmus recorded, with the right counts, and the
//! colour target replayed to the very bytes litmus wrote.

use crate::common;

use std::path::Path;
use std::process::Command;

use crate::common::temp_dir;

use crate::common::PYTHON;

/// `litmus ARGS` on lavapipe: a capture is of one named device.
fn on_lavapipe(dir: &Path, args: &[&str]) -> std::process::Output {
    common::litmus()
        .args(args)
        .args(["--device", "llvmpipe"])
        .current_dir(dir)
        .output()
        .unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn inspect(capture: &Path) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/capture/inspect.py");
    let o = Command::new(PYTHON)
        .arg(script)
        .arg(capture)
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "inspect.py {}: {:?}: {}",
        capture.display(),
        o.status,
        text(&o)
    );
    serde_json::from_slice(&o.stdout).expect("inspect.py prints JSON")
}

#[test]
fn a_captured_frame_replays_in_renderdoc_with_the_draws_litmus_recorded() {
    if !common::require_renderdoc() {
        return;
    }
    let dir = temp_dir("capture");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let scene = scene.to_str().unwrap();
    let o = on_lavapipe(
        &dir,
        &["render", scene, "-o", "frame.png", "--capture", "frame.rdc"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "",
        "no validation message"
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("capture: frame.rdc"),
        "{}",
        text(&o)
    );
    // Nothing but the capture and the image is left behind.
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["frame.png", "frame.rdc"]);

    let v = inspect(&dir.join("frame.rdc"));
    assert_eq!(v["vulkan"], true);
    // One indexed draw per object of the scene, each with its mesh's 3 indices a triangle.
    let prepared =
        litmus::scene::prepare(&litmus::scene::format::load(Path::new(scene)).unwrap()).unwrap();
    let expected: Vec<u64> = prepared
        .draws
        .iter()
        .map(|d| 3 * d.mesh.triangle_count() as u64)
        .collect();
    let draws: Vec<u64> = v["draws"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            assert_eq!(d["name"], "vkCmdDrawIndexed()");
            d["indices"].as_u64().unwrap()
        })
        .collect();
    assert_eq!(draws, expected);
    assert_eq!(draws.len(), 5);
    assert_eq!(v["rendering_passes"], 1);
    assert_eq!(v["copies"], serde_json::json!(["vkCmdCopyImageToBuffer()"]));
    // One Phong pipeline; a frame descriptor set and one per material.
    let r = &v["resources"];
    assert_eq!(r["Graphics Pipeline"], 1, "{r}");
    assert_eq!(
        r["Descriptor Set"],
        1 + prepared.materials.len() as u64,
        "{r}"
    );
    assert_eq!(r["Descriptor Layout"], 2, "{r}");
    assert_eq!(r["Shader Module"], 2, "{r}");
    let last = &v["last_draw"];
    assert_eq!(last["pipeline_bound"], true);
    assert_eq!(
        last["descriptor_sets_bound"], 2,
        "set 0 frame, set 1 material"
    );
    assert_eq!(last["index_buffer_bound"], true);
    assert_eq!(last["viewport"], serde_json::json!([640.0, 480.0]));
    // The blocks as RenderDoc decodes them at the last draw: the frame's lights and viewer,
    // the material of the last object, the specialization constants of the pipeline.
    let u = &v["uniforms"];
    let scene = &prepared.scene;
    // The light count, local viewer and two-sided, read through config_index (layout.glsl).
    assert_eq!(u["frame"]["config_index"], serde_json::json!([0]));
    assert_eq!(
        u["frame"]["config"],
        serde_json::json!([
            [scene.lights.len(), 1, scene.lighting.two_sided as i32, 0],
            [0, 0, 0, 0]
        ])
    );
    let material = &prepared.materials[prepared.draws.last().unwrap().material];
    assert_eq!(
        u["material"]["diffuse"],
        serde_json::json!(material.diffuse)
    );
    assert_eq!(
        u["material"]["shininess"],
        serde_json::json!([material.shininess])
    );
    let spec = &u["Specialization Constants"];
    assert_eq!(
        spec["SPEC_LIGHT_COUNT"],
        serde_json::json!([scene.lights.len()])
    );
    assert_eq!(spec["SPEC_TERM"], serde_json::json!([0]));
    // RenderDoc's replay of the frame on this machine's driver gives litmus's image.
    let png = litmus::pixels::Rgba8::read_png(&dir.join("frame.png")).unwrap();
    let ct = &v["color_target"];
    assert_eq!(
        (ct["width"].as_u64(), ct["height"].as_u64()),
        (Some(640), Some(480))
    );
    let replayed: Vec<u8> = (0..ct["hex"].as_str().unwrap().len() / 2)
        .map(|i| u8::from_str_radix(&ct["hex"].as_str().unwrap()[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    assert!(
        replayed == png.pixels,
        "the replayed colour target differs from frame.png"
    );
}

/// `dump --capture-frame N`: frame N alone in the capture, the frames around it in flight.
#[test]
fn a_dump_captures_the_frame_it_is_asked_for() {
    if !common::require_renderdoc() {
        return;
    }
    let dir = temp_dir("capture-dump");
    let o = on_lavapipe(
        &dir,
        &[
            "dump",
            "--frames",
            "6",
            "--orbit",
            "90",
            "--capture-frame",
            "3",
            "--out",
            "d",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("capture: d/frame_3.rdc"));
    let v = inspect(&dir.join("d/frame_3.rdc"));
    assert_eq!(v["draws"].as_array().unwrap().len(), 5, "one frame's draws");
    assert_eq!(v["rendering_passes"], 1, "one frame");
    let png = litmus::pixels::Rgba8::read_png(&dir.join("d/frame_3.png")).unwrap();
    let hex = v["color_target"]["hex"].as_str().unwrap();
    let replayed: Vec<u8> = (0..hex.len() / 2)
        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    assert!(replayed == png.pixels, "the capture holds frame 3");
    // The frames are the same as without a capture.
    let o = on_lavapipe(
        &dir,
        &["dump", "--frames", "6", "--orbit", "90", "--out", "plain"],
    );
    assert!(o.status.success(), "{}", text(&o));
    for i in 0..6 {
        let f = format!("frame_{i}.png");
        assert!(
            std::fs::read(dir.join("d").join(&f)).unwrap()
                == std::fs::read(dir.join("plain").join(&f)).unwrap(),
            "{f}"
        );
    }
    for (args, said) in [
        (
            &[
                "dump",
                "--frames",
                "6",
                "--capture-frame",
                "6",
                "--out",
                "e",
            ][..],
            "--capture-frame 6: not a frame this run renders (frames 0..6)",
        ),
        (
            &[
                "dump",
                "--frames",
                "6",
                "--shard",
                "1/2",
                "--capture-frame",
                "3",
                "--out",
                "e",
            ][..],
            "--capture-frame 3: not a frame this run renders (frames 0..6, --shard 1/2)",
        ),
    ] {
        let o = on_lavapipe(&dir, args);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(said), "{}", text(&o));
        assert!(!dir.join("e").exists(), "nothing made");
    }
}

#[test]
fn capture_mistakes_are_clear() {
    let dir = temp_dir("capture-bad");
    for (args, code, said) in [
        (
            &["render", "--capture", "frame.png"][..],
            2,
            "--capture frame.png: litmus writes RenderDoc captures here; give a name ending .rdc",
        ),
        (
            &["render", "--capture", "nodir/f.rdc"][..],
            2,
            "--capture nodir/f.rdc: the directory nodir does not exist",
        ),
        (
            &["render", "--backend", "cpu", "--capture", "f.rdc"][..],
            2,
            "--capture: RenderDoc captures Vulkan frames; the CPU backend has none",
        ),
    ] {
        let o = on_lavapipe(&dir, args);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).starts_with(&format!("litmus: error: {said}")),
            "{}",
            text(&o)
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "{args:?} wrote a file"
        );
    }
}

/// Under RenderDoc's capture layer lavapipe reports Vulkan 1.2 (RenderDoc 1.24 supports no
/// more) with VK_KHR_dynamic_rendering and VK_KHR_synchronization2: litmus takes the extension
/// path there (src/gpu/dispatch.rs), and must draw the same pixels as on the core 1.3 path.
#[test]
fn the_vulkan_1_2_extension_path_draws_the_same_pixels() {
    if !common::require_renderdoc() {
        return;
    }
    let dir = temp_dir("khr12");
    let layered = |args: &[&str]| {
        crate::common::litmus()
            .args(args)
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .env("ENABLE_VULKAN_RENDERDOC_CAPTURE", "1")
            .output()
            .unwrap()
    };
    let o = layered(&["info", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let lavapipe = v["devices"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"].as_str().unwrap().contains("llvmpipe"))
        .expect("lavapipe listed");
    assert_eq!(lavapipe["api_version"], "1.2.0");
    assert_eq!(
        lavapipe["api"],
        "Vulkan 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2"
    );
    for shading in ["phong", "gouraud", "flat"] {
        let (a, b) = (format!("khr-{shading}.png"), format!("core-{shading}.png"));
        let o = layered(&[
            "render",
            "--device",
            "llvmpipe",
            "--shading",
            shading,
            "-o",
            &a,
        ]);
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(String::from_utf8_lossy(&o.stderr), "");
        let o = on_lavapipe(&dir, &["render", "--shading", shading, "-o", &b]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(
            std::fs::read(dir.join(&a)).unwrap() == std::fs::read(dir.join(&b)).unwrap(),
            "{shading}: the 1.2 extension path drew other pixels"
        );
    }
}
