//! `litmus lint`: scene files checked as a render would load them, nothing rendered.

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
