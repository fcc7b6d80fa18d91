//! `litmus`, the command line: a thin layer over the library (parsing, printing, exit codes).

mod cli;

fn main() {
    keep_freed_memory();
    quiet_on_a_closed_pipe();
    std::process::exit(cli::main());
}

/// `litmus conform --list | head`: stdout closed early is the reader's choice, not a failure to
/// report with a panic. Exit as a process killed by SIGPIPE would (128 + 13), silently. (SIGPIPE
/// itself stays ignored: the conformance runner must survive writing to a worker that died.)
fn quiet_on_a_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map_or("", String::as_str);
        if msg.starts_with("failed printing to std") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

/// Let glibc's allocator keep freed memory for reuse instead of returning it to the kernel: the
/// driver (lavapipe, in this process) allocates and frees megabytes of bin and vertex memory every
/// frame, and each fresh mmap costs a page fault per 4 KiB page, zeroed. Measured on the 512x512
/// bench sphere: 183,000 page faults in 200 frames down to 33,000, 13% less CPU time, the steady
/// frame 8.9 -> 7.3 ms (docs/performance.md). Blocks over 32 MiB (meshes) are still mapped.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    // From glibc's <malloc.h>.
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    unsafe extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    // SAFETY: mallopt only sets allocator parameters; called before any thread starts.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}
