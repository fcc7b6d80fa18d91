//! Fuzz the OBJ/MTL loading path up to the mesh the renderer would upload: any bytes must give
//! meshes or an input error, never a panic. The input is `OBJ \0 MTL`: the OBJ names the MTL.
#![no_main]

use libfuzzer_sys::fuzz_target;
use litmus::scene::mesh::{MeshSource, load};

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("litmus-fuzz-obj-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &b""[..]),
    };
    let mut text = b"mtllib m.mtl\n".to_vec();
    text.extend_from_slice(obj);
    if std::fs::write(dir.join("m.obj"), &text).is_err()
        || std::fs::write(dir.join("m.mtl"), mtl).is_err()
    {
        return;
    }
    if let Ok(parts) = load(&MeshSource::Obj(dir.join("m.obj")), &dir) {
        for p in parts {
            // What the upload would read: finite positions and normals.
            for v in &p.mesh.vertices {
                assert!(
                    v.position
                        .iter()
                        .chain(&v.normal)
                        .chain(&v.face_normal)
                        .all(|x| x.is_finite()),
                    "{v:?}"
                );
            }
        }
    }
});
