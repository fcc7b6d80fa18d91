//! Fuzz the scene parser: any bytes must give a scene or an input error, never a panic; small
//! procedural scenes are also prepared (meshes generated, materials resolved).
#![no_main]

use libfuzzer_sys::fuzz_target;
use litmus::scene::{self, MeshSource};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(s) = scene::format::parse_str(text, "fuzz.toml", ".".into()) else {
        return;
    };
    // Keep each run fast: prepare only small procedural scenes (no files are read).
    let small = s
        .objects
        .iter()
        .all(|o| o.mesh.procedural_triangles().is_some_and(|t| t <= 20_000))
        && s.objects.len() <= 8
        && !s
            .objects
            .iter()
            .any(|o| matches!(o.mesh, MeshSource::Obj(_)));
    if small {
        let _ = scene::prepare(&s);
    }
});
