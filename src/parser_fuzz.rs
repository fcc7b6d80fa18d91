//! Parser fuzzing (cargo-fuzz, fuzz/): the targets' bodies, here so that `cargo test` replays
//! every seed and every crash the fuzzers found through the very code the fuzzers run
//! (tests/it/parser_fuzz_seeds.rs). Not `litmus fuzz` (src/fuzz/mod.rs), which fuzzes drivers with
//! generated scenes. Each returns whether the input was accepted; a panic is the bug.

use std::path::Path;

use crate::scene::mesh::load;
use crate::scene::{self, MeshSource};

/// Scene text: parsed; small procedural scenes are also prepared (meshes generated, materials
/// resolved). Returns the parse-and-prepare result, Ok for a usable scene.
pub fn scene_input(data: &[u8]) -> crate::error::Result<()> {
    let Ok(text) = std::str::from_utf8(data) else {
        return Err(crate::error::Error::input("not UTF-8"));
    };
    let s = scene::format::parse_str(text, "fuzz.toml", ".".into())?;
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
        scene::prepare(&s)?;
    }
    Ok(())
}

/// `OBJ bytes, NUL, MTL bytes`, written into `dir` as m.obj (which names m.mtl) and m.mtl, then
/// loaded to the meshes the renderer would upload: every position and normal must be finite.
pub fn obj_input(data: &[u8], dir: &Path) -> crate::error::Result<()> {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &b""[..]),
    };
    let mut text = b"mtllib m.mtl\n".to_vec();
    text.extend_from_slice(obj);
    std::fs::write(dir.join("m.obj"), &text)
        .and_then(|_| std::fs::write(dir.join("m.mtl"), mtl))
        .map_err(|e| crate::error::Error::runtime(format!("{}: {e}", dir.display())))?;
    let parts = load(&MeshSource::Obj(dir.join("m.obj")), dir, None)?;
    for p in parts {
        for v in p
            .mesh
            .vertices
            .iter()
            .chain(&p.mesh.flat_corners(0..p.mesh.triangle_count()))
        {
            assert!(
                v.position.iter().chain(&v.normal).all(|x| x.is_finite()),
                "a non-finite vertex would be uploaded: {v:?}"
            );
        }
    }
    Ok(())
}
