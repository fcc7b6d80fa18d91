//! The integration tests that need both Vulkan drivers, lavapipe and SwiftShader, visible to the
//! test process and to every litmus it starts: SwiftShader's ICD is added to the loader's
//! VK_ADD_DRIVER_FILES here, before main, so each test names the device it means. Without
//! SwiftShader (`apt-get install chromium`) its tests fail, unless LITMUS_TEST_ALLOW_SKIP=1.
//!
//! `cargo test --test drivers MODULE::` runs one module's tests.

#[path = "../common/mod.rs"]
mod common;

mod agreement;
mod amber;
mod bundle;
mod cli;
mod conform;
mod depth;
mod deqp;
mod fuzz;
mod grade;
mod grade_class;
mod mutants;
mod suite;

/// Run by the C runtime from .init_array before main: the one moment the process certainly has
/// one thread, so setting the environment cannot race a reader (the Vulkan loader reads it
/// with getenv, outside std's lock).
extern "C" fn add_swiftshader() {
    if std::path::Path::new(common::SWIFTSHADER_ICD).exists() {
        // SAFETY: before main, no other thread exists to read or write the environment.
        unsafe { std::env::set_var("VK_ADD_DRIVER_FILES", common::SWIFTSHADER_ICD) };
    }
}

#[used]
#[unsafe(link_section = ".init_array")]
static ADD_SWIFTSHADER: extern "C" fn() = add_swiftshader;
