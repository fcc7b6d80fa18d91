//! `litmus lint` (a scene checked, nothing rendered) and `litmus gallery` (the lecture's figures).

use super::*;

#[derive(Args, Debug)]
pub(super) struct LintArgs {
    /// Scene files (TOML; `-` reads one from stdin).
    #[arg(required = true)]
    pub(super) scenes: Vec<PathBuf>,
}

/// `litmus lint`: each file loaded and prepared as a render would, nothing rendered or written.
pub(super) fn lint(a: &LintArgs) -> Result<()> {
    let mut bad = Vec::new();
    for p in &a.scenes {
        let checked = load_scene(Some(p)).and_then(|s| {
            // A conformance case's golden image must be there to be judged against.
            if let Some(r) = s.expect.as_ref().and_then(|e| e.reference.as_ref()) {
                r.check_present()?;
            }
            Ok((scene::prepare(&s)?, s))
        });
        match checked {
            Ok((prepared, s)) => println!(
                "{}: ok ({}, {}, {}{})",
                p.display(),
                count(s.objects.len(), "object"),
                count(prepared.triangle_count(), "triangle"),
                count(s.lights.len(), "light"),
                s.expect.as_ref().map_or(String::new(), |e| format!(
                    "; a conformance case, compare: {}{}",
                    e.method().describe(),
                    e.reference
                        .as_ref()
                        .map_or(String::new(), |r| format!(" against {}", r.path.display()))
                ))
            ),
            // One file: its error is the command's. Several: each printed, then a summary.
            Err(e) if a.scenes.len() == 1 => return Err(e),
            Err(e) => {
                eprintln!("litmus: error: {e}");
                bad.push(p.display().to_string());
            }
        }
    }
    if bad.is_empty() {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{} of {} scene files have errors: {}",
            bad.len(),
            a.scenes.len(),
            bad.join(", ")
        )))
    }
}

#[derive(Args, Debug)]
pub(super) struct GalleryArgs {
    /// Output directory: one PNG per figure and index.html.
    #[arg(long, default_value = "gallery", value_name = "DIR")]
    pub(super) out: PathBuf,
    /// Which implementation renders.
    #[arg(long, value_enum, default_value = "gpu")]
    pub(super) backend: Backend,
    /// Print the files written as one JSON object on stdout (the human lines go to stderr).
    #[arg(long)]
    pub(super) json: bool,
}

pub(super) fn gallery(a: &GalleryArgs, opts: &GpuOptions) -> Result<()> {
    let start = Instant::now();
    let written = litmus::gallery::make(&a.out, a.backend, opts)?;
    let index = a.out.join("index.html");
    let seconds = start.elapsed().as_secs_f64();
    let human = |line: String| {
        if a.json {
            eprintln!("{line}")
        } else {
            println!("{line}")
        }
    };
    for (f, w, h) in &written {
        human(format!("{}: {w}x{h}", a.out.join(f).display()));
    }
    human(format!(
        "{}: open it in a browser ({seconds:.2} s)",
        index.display()
    ));
    if a.json {
        let sheets: Vec<_> = written
            .iter()
            .map(|(f, w, h)| {
                serde_json::json!({ "file": a.out.join(f).display().to_string(), "width": w, "height": h })
            })
            .collect();
        let json = serde_json::json!({
            "out": a.out.display().to_string(),
            "index": index.display().to_string(),
            "sheets": sheets,
            "seconds": seconds,
        });
        println!("{}", serde_json::to_string_pretty(&json).expect("JSON"));
    }
    Ok(())
}
