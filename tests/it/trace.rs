//! `--trace`: an ordered log of Vulkan objects and commands, in which every object created is
//! destroyed again.

use crate::common;

use std::collections::BTreeMap;

/// Objects created (or allocated) and not destroyed (or freed), from a trace.
fn leaks(trace: &str) -> Vec<String> {
    let mut live: BTreeMap<String, String> = BTreeMap::new();
    let mut pools: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in trace.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["create", kind, handle, ..] => {
                assert!(
                    live.insert(format!("{kind} {handle}"), line.to_string())
                        .is_none(),
                    "created twice: {line}"
                );
            }
            [
                "allocate",
                "DescriptorSet",
                handle,
                "from",
                "pool",
                pool,
                ..,
            ] => {
                pools
                    .entry(pool.to_string())
                    .or_default()
                    .push(handle.to_string());
                live.insert(format!("DescriptorSet {handle}"), line.to_string());
            }
            ["allocate", "CommandBuffer", handle, ..] => {
                live.insert(format!("CommandBuffer {handle}"), line.to_string());
            }
            ["allocate", "Memory", "for", kind, handle, ..] => {
                live.insert(format!("Memory {kind} {handle}"), line.to_string());
            }
            ["destroy", "DescriptorPool", handle, ..] => {
                for s in pools.remove(*handle).unwrap_or_default() {
                    live.remove(&format!("DescriptorSet {s}"));
                }
                assert!(
                    live.remove(&format!("DescriptorPool {handle}")).is_some(),
                    "destroyed but never created: {line}"
                );
            }
            ["destroy", kind, handle, ..] => {
                assert!(
                    live.remove(&format!("{kind} {handle}")).is_some(),
                    "destroyed but never created: {line}"
                );
            }
            ["free", "CommandBuffer", handle, ..] => {
                assert!(
                    live.remove(&format!("CommandBuffer {handle}")).is_some(),
                    "freed but never allocated: {line}"
                );
            }
            ["free", "Memory", "for", kind, handle, ..] => {
                assert!(
                    live.remove(&format!("Memory {kind} {handle}")).is_some(),
                    "freed but never allocated: {line}"
                );
            }
            _ => {}
        }
    }
    live.into_values().collect()
}

#[test]
fn a_render_and_a_dump_destroy_every_object_they_create() {
    let dir = common::temp_dir("trace");
    for (tag, args) in [
        (
            "render",
            vec!["--trace", "render.txt", "render", "-o", "out.png"],
        ),
        (
            "dump",
            vec![
                "--trace", "dump.txt", "dump", "--frames", "4", "--depth", "--orbit", "90",
                "--out", "frames",
            ],
        ),
        (
            "exr",
            vec![
                "--trace", "exr.txt", "dump", "--frames", "2", "--format", "exr", "--out", "hdr",
            ],
        ),
    ] {
        let o = crate::common::litmus()
            .args(&args)
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{tag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let trace = std::fs::read_to_string(dir.join(format!("{tag}.txt"))).unwrap();
        assert!(trace.starts_with("create Instance "), "{tag}");
        assert!(
            trace.trim_end().ends_with(&format!(
                "destroy Instance {}",
                trace.split_whitespace().nth(2).unwrap()
            )),
            "{tag}: the instance goes last"
        );
        for needle in [
            "create Device",
            "create Pipeline",
            "begin rendering",
            "draw ",
            "copy Image",
            "barrier image",
            "submit",
            "wait Fence",
        ] {
            assert!(trace.contains(needle), "{tag}: no `{needle}` in the trace");
        }
        let left = leaks(&trace);
        assert!(
            left.is_empty(),
            "{tag}: created and never destroyed:\n{}",
            left.join("\n")
        );
        if tag == "dump" {
            // Three frame slots in flight, each with its own targets, and depth read back.
            assert_eq!(trace.matches("create Image 0x").count(), 6, "{tag}");
            assert!(trace.contains("copy Image") && trace.contains("depth -> Buffer"));
        }
        if tag == "exr" {
            assert!(
                trace.contains("format=R32G32B32A32_SFLOAT")
                    && trace.contains("phong_perspective_hdr")
            );
        }
    }
    // Without --trace, nothing is written.
    let o = crate::common::litmus()
        .args(["render", "-o", "quiet.png"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(o.stderr.is_empty());
}

#[test]
fn the_leak_check_itself_finds_a_leak() {
    let trace = "create Instance 0x1\ncreate Buffer 0x2 \"b\"\nallocate Memory for buffer 0x2 \"b\"\nfree Memory for buffer 0x2 \"b\"\ndestroy Instance 0x1\n";
    assert_eq!(leaks(trace), ["create Buffer 0x2 \"b\""]);
}
