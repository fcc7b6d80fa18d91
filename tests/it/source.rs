//! Rules the source text keeps, checked over src/ and build.rs: every `unsafe` block says why
//! it is sound, in a `// SAFETY:` comment directly above it (comment and attribute lines only
//! between the two).

use std::path::{Path, PathBuf};

/// `file:line` of each `unsafe {` in `text` without a SAFETY comment directly above it, and
/// how many blocks there are.
fn unexplained_unsafe(file: &str, text: &str) -> (usize, Vec<String>) {
    let lines: Vec<&str> = text.lines().collect();
    let (mut blocks, mut missing) = (0, Vec::new());
    for (i, line) in lines.iter().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        // `unsafe {` and `unsafe{`, not `unsafe fn`, `unsafe impl` or `unsafe extern`.
        let n = code.match_indices("unsafe").filter(|(at, _)| {
            let before_ok = code[..*at]
                .chars()
                .last()
                .is_none_or(|c| !c.is_alphanumeric() && c != '_');
            let after = code[at + "unsafe".len()..].trim_start();
            before_ok && after.starts_with('{')
        });
        for _ in n {
            blocks += 1;
            let explained = lines[..i]
                .iter()
                .rev()
                .take_while(|l| {
                    let t = l.trim_start();
                    t.starts_with("//") || t.starts_with("#[")
                })
                .any(|l| l.contains("SAFETY:"));
            if !explained {
                missing.push(format!("{file}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    (blocks, missing)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_unsafe_block_says_why_it_is_sound() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("build.rs")];
    rust_files(&root.join("src"), &mut files);
    files.sort();
    let (mut blocks, mut missing) = (0, Vec::new());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let name = f.strip_prefix(root).unwrap().display().to_string();
        let (b, m) = unexplained_unsafe(&name, &text);
        blocks += b;
        missing.extend(m);
    }
    // The crate's Vulkan calls are most of them: a count far below means the scan broke.
    assert!(blocks >= 100, "only {blocks} unsafe blocks found");
    assert!(
        missing.is_empty(),
        "{} of {blocks} unsafe blocks have no `// SAFETY:` comment directly above:\n{}",
        missing.len(),
        missing.join("\n")
    );
}

#[test]
fn an_unexplained_unsafe_block_is_named_and_a_function_is_not_a_block() {
    let text = "\
unsafe fn f() {}
fn g() {
    // SAFETY: nothing to uphold.
    #[allow(unused_unsafe)]
    let a = unsafe { f() };
    // Not a safety comment.
    let b = unsafe { f() };
    let c = |d: u8| unsafe { f() }; // SAFETY: too late, on the same line
}
";
    let (blocks, missing) = unexplained_unsafe("x.rs", text);
    assert_eq!(blocks, 3);
    assert_eq!(
        missing,
        [
            "x.rs:7: let b = unsafe { f() };",
            "x.rs:8: let c = |d: u8| unsafe { f() }; // SAFETY: too late, on the same line"
        ]
    );
}
