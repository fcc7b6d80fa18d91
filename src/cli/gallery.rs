//! `litmus gallery`: the lecture's figures.

use super::*;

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
