//! Fuzz the OBJ/MTL loading path up to the mesh the renderer would upload: any bytes must give
//! meshes or an input error, never a panic. The input is `OBJ \0 MTL`: the OBJ names the MTL.
//! The body is `litmus::parser_fuzz::obj_input`, which `cargo test` also runs on every seed.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("litmus-fuzz-obj-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = litmus::parser_fuzz::obj_input(data, &dir);
    }
});
