//! Fuzz the scene parser: any bytes must give a scene or an input error, never a panic; small
//! procedural scenes are also prepared. The body is `litmus::parser_fuzz::scene_input`, which
//! `cargo test` also runs on every seed (tests/it/parser_fuzz_seeds.rs).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = litmus::parser_fuzz::scene_input(data);
});
