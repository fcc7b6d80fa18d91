//! The layering the crate's modules keep: the data's path, scene -> model -> cpu / gpu ->
//! metrics -> explain, over a base of the reporter, errors, files and images; the backend seam
//! and the capabilities (check, dump, conform, grade, fuzz, ...) above it, the facade (api.rs)
//! above them. Every module of the library is listed: one not listed is refused. A module may name (`crate::X`) only modules of its own layer or
//! below, so no cycle can come back between them; this test reads the sources and fails naming
//! the file and the import that breaks it.

use std::collections::BTreeSet;
use std::path::Path;

/// The layers, lowest first; modules in one layer may not name each other unless listed
/// together in `SIBLINGS`.
const LAYERS: &[&[&str]] = &[
    // What the library says while it works: every layer may report.
    &["progress"],
    &["error"],
    &["memory"],
    &["files"],
    &["pixels", "shader_interface", "shard"],
    &["scene"],
    &["model", "parser_fuzz"],
    &["cpu", "gpu"],
    &["metrics"],
    &["explain"],
    // Above the data's path: the seam of the two backends, then the capabilities, each a
    // command's library module, then the facade; the command line (src/cli/, the binary) is
    // above them all and is no module of the library.
    &["judge", "stats"],
    &["backend"],
    &["check", "footprint"],
    &["dump"],
    &["conform", "gallery", "bench"],
    &["amber", "bundle", "grade", "view"],
    &["fuzz"],
    &["api"],
];

/// Same-layer pairs allowed to name each other: none (the two backends stay independent).
const SIBLINGS: &[(&str, &str)] = &[];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// Every `crate::NAME` a module's files use, with the file.
fn imports(root: &Path, module: &str) -> Vec<(String, String)> {
    let mut files = Vec::new();
    let single = root.join(format!("{module}.rs"));
    if single.is_file() {
        files.push(single);
    }
    let dir = root.join(module);
    if dir.is_dir() {
        let mut stack = vec![dir];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    files.push(p);
                }
            }
        }
    }
    assert!(!files.is_empty(), "no source for module {module}");
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (i, _) in text.match_indices("crate::") {
            let name: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            out.push((f.display().to_string(), name));
        }
    }
    out
}

/// The imports of `root` (a `src` folder) against the layering, one line each.
fn violations(root: &Path) -> (usize, BTreeSet<String>) {
    let mut broken = BTreeSet::new();
    let mut checked = 0;
    for (rank, modules) in LAYERS.iter().enumerate() {
        for &m in *modules {
            for (file, name) in imports(root, m) {
                checked += 1;
                let ok = name == m
                    || match layer(&name) {
                        Some(r) if r < rank => true,
                        Some(r) if r == rank => SIBLINGS.contains(&(m, name.as_str())),
                        _ => false,
                    };
                if !ok {
                    broken.insert(format!("{file}: `{m}` names crate::{name}"));
                }
            }
        }
    }
    (checked, broken)
}

#[test]
fn modules_name_only_their_layer_and_below() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (checked, broken) = violations(&root);
    assert!(
        checked > 50,
        "only {checked} imports found: is the source where it was?"
    );
    assert!(
        broken.is_empty(),
        "imports against the layering:\n{}",
        broken.into_iter().collect::<Vec<_>>().join("\n")
    );
}

/// The check catches what it is for: in a tree where the scene format reaches up into the
/// compare (the cycle the last sessions had) and the CPU model into the GPU, both are named,
/// and nothing else.
#[test]
fn an_upward_or_sideways_import_is_named() {
    let root = std::env::temp_dir().join(format!("litmus-layering-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("scene")).unwrap();
    for m in LAYERS.iter().flat_map(|l| l.iter()) {
        // Each names the errors, but the modules below them.
        let text = match layer(m) < layer("error") {
            true => "",
            false => "use crate::error::Result;\n",
        };
        std::fs::write(root.join(format!("{m}.rs")), text).unwrap();
    }
    std::fs::write(
        root.join("scene/expect.rs"),
        "use crate::metrics::Method;\nuse crate::scene::format;\n",
    )
    .unwrap();
    std::fs::write(
        root.join("cpu.rs"),
        "fn f() { crate::gpu::x(); crate::model::y(); }\n",
    )
    .unwrap();
    let (_, broken) = violations(&root);
    let _ = std::fs::remove_dir_all(&root);
    let want: BTreeSet<String> = [
        format!("{}: `cpu` names crate::gpu", root.join("cpu.rs").display()),
        format!(
            "{}: `scene` names crate::metrics",
            root.join("scene/expect.rs").display()
        ),
    ]
    .into_iter()
    .collect();
    assert_eq!(broken, want);
}

/// The library's files (src/ but the binary's src/main.rs and src/cli/) that name `needle`.
fn library_files_naming(needle: &str) -> Vec<String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut stack = vec![src.clone()];
    let mut found = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(&src).unwrap().display().to_string();
            if rel == "cli" || rel == "main.rs" {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs")
                && std::fs::read_to_string(&p).unwrap().contains(needle)
            {
                found.push(rel);
            }
        }
    }
    found.sort();
    found
}

/// The library depends on no command line at run time but where conform/protocol.rs says: the
/// one place that finds the program to start (`WorkerProgram`, the litmus binary by default,
/// never the program using the library) and the one place that names its worker command.
#[test]
fn the_library_starts_the_litmus_binary_only_through_the_worker_protocol() {
    assert_eq!(
        library_files_naming("current_exe("),
        ["conform/protocol.rs"]
    );
    assert_eq!(
        library_files_naming("\"conform-worker\""),
        ["conform/runner.rs"]
    );
}

/// Every module of the library has its layer: a new one must be placed before it is used.
#[test]
fn every_library_module_has_a_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut unplaced = Vec::new();
    for e in std::fs::read_dir(&src).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        let module = name.strip_suffix(".rs").unwrap_or(&name).to_string();
        if !["cli", "main", "lib"].contains(&module.as_str()) && layer(&module).is_none() {
            unplaced.push(module);
        }
    }
    assert!(unplaced.is_empty(), "modules without a layer: {unplaced:?}");
    assert!(LAYERS.iter().map(|l| l.len()).sum::<usize>() > 25);
}
