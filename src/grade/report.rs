//! The grade for people and for programs: the table a student reads at a glance, its JSON, and
//! an HTML page with each failing term's pictures (yours, the model's, their difference, the
//! named mistake's) and its worst pixel explained.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::json;

use super::{Diagnosis, Grade, TermResult, Verdict, all_parts};
use crate::conform::worker::image_dir;
use crate::error::{Error, Result};
use crate::explain::pixel::{PixelExplanation, Shade};
use crate::explain::terms::Terms;
use crate::gpu::mutant;
use crate::pixels::write_atomic;

fn v3(v: [f32; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

fn px(v: [u8; 4]) -> String {
    format!("({}, {}, {})", v[0], v[1], v[2])
}

/// The user's and the model's pixel: red, green, blue, and the alpha too when the two differ
/// in it (a wrong alpha alone would otherwise read as two equal colors).
pub(crate) fn px_pair(yours: [u8; 4], model: [u8; 4]) -> (String, String) {
    if yours[3].abs_diff(model[3]) > super::TOLERANCE {
        let with_alpha = |v: [u8; 4]| format!("({}, {}, {}, alpha {})", v[0], v[1], v[2], v[3]);
        (with_alpha(yours), with_alpha(model))
    } else {
        (px(yours), px(model))
    }
}

/// The model's numbers for `term` at one point, a line each.
fn term_lines(t: &Terms, term: &str, out: &mut Vec<String>) {
    out.push(format!("n = {}, v = {}", v3(t.n), v3(t.v)));
    match term {
        "emissive" => out.push(format!("e_mat = {}", v3(t.emissive))),
        "ambient" => out.push(format!("a_global*a_mat = {}", v3(t.global_ambient))),
        _ => {}
    }
    // The lights that matter most here, at most four (a case has up to sixteen).
    let weight = |l: &crate::explain::terms::LightTerms| {
        let v = match term {
            "ambient" => l.ambient,
            "diffuse" | "two_sided" => l.diffuse,
            "specular" | "viewer" => l.specular,
            _ => l.contribution,
        };
        (v[0] + v[1] + v[2]) * l.attenuation * l.spot
    };
    let mut lights: Vec<&crate::explain::terms::LightTerms> = t.lights.iter().collect();
    if lights.len() > 4 {
        lights.sort_by(|a, b| weight(b).total_cmp(&weight(a)).then(a.index.cmp(&b.index)));
        lights.truncate(4);
        lights.sort_by_key(|l| l.index);
    }
    for l in lights {
        let head = format!("light {} ({})", l.index, l.kind);
        let line = match term {
            "ambient" => format!(
                "{head}: a_i*a_mat = {}, times att*spot = {:.4}",
                v3(l.ambient),
                l.attenuation * l.spot
            ),
            "diffuse" | "two_sided" => format!(
                "{head}: l = {}, n.l = {:.4}, max(n.l,0)*d_i*d_mat = {}",
                v3(l.l),
                l.n_dot_l,
                v3(l.diffuse)
            ),
            "specular" | "viewer" => format!(
                "{head}: l = {}, h = {}, n.l = {:.4}, n.h = {:.4}, S = {}, f*max(n.h,0)^S*s_i*s_mat = {}",
                v3(l.l),
                v3(l.h),
                l.n_dot_l,
                l.n_dot_h,
                t.shininess,
                v3(l.specular)
            ),
            "attenuation" => format!(
                "{head}: d = {:.4}, att = 1/(k0 + k1 d + k2 d^2) = {:.5}",
                l.d, l.attenuation
            ),
            "spot" => match (l.spot_cos, l.spot_cos_cutoff) {
                (Some(c), Some(k)) => format!(
                    "{head}: -l.s = {c:.5} against cos(cutoff) = {k:.5}: spot = {:.5}",
                    l.spot
                ),
                _ => format!("{head}: no spot light, spot = 1"),
            },
            _ => format!(
                "{head}: contribution att*spot*(ambient + diffuse + specular) = {}",
                v3(l.contribution)
            ),
        };
        out.push(line);
    }
    match t.lights.len() {
        0..=4 => {}
        5 => out.push("(the other light adds less here)".into()),
        n => out.push(format!("(the other {} lights add less here)", n - 4)),
    }
    out.push(format!(
        "the sum {}, clamped {}",
        v3(t.sum),
        v3([t.color[0], t.color[1], t.color[2]])
    ));
}

/// The model's equation at an explained pixel for `term`, as the pixel's shading mode
/// evaluates it.
pub fn model_numbers(e: &PixelExplanation, term: &str) -> Vec<String> {
    let mut out = Vec::new();
    match &e.shade {
        Some(Shade::Phong { terms, .. }) => {
            out.push("Phong: lit at the pixel".into());
            term_lines(terms, term, &mut out);
        }
        Some(Shade::Flat { terms }) => {
            out.push("flat: lit once, at the triangle's first vertex with its face normal".into());
            term_lines(terms, term, &mut out);
        }
        Some(Shade::Gouraud { corners, .. }) => {
            // The corner that weighs most in this pixel's interpolated color.
            let w = e
                .geometry
                .as_ref()
                .map_or([1.0, 0.0, 0.0], |g| g.perspective);
            let k = (0..3).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap_or(0);
            out.push(format!(
                "Gouraud: lit at the corners, colors interpolated; corner {k} (weight {:.3}):",
                w[k]
            ));
            if let Some(t) = corners.get(k) {
                term_lines(t, term, &mut out);
            }
        }
        Some(Shade::Unlit { .. }) => out.push("unlit".into()),
        None => out.push("the model covers nothing here: the background".into()),
    }
    out
}

fn verdict_word(t: &TermResult) -> &'static str {
    match t.verdict {
        Verdict::Pass => "pass",
        Verdict::Fail => "FAIL",
        Verdict::NotJudged => "not judged",
        Verdict::Untested => "untested",
        Verdict::NotRun => "not run",
    }
}

fn diagnosis_of<'g>(g: &'g Grade, term: &str) -> Option<&'g Diagnosis> {
    g.diagnosis.iter().find(|d| d.term == term)
}

/// The mistake column: the named mistake, or why there is none.
fn mistake_cell(g: &Grade, t: &TermResult) -> String {
    match (t.verdict, diagnosis_of(g, t.term)) {
        (Verdict::Fail, Some(d)) => match d.mistake {
            Some(m) => m.to_string(),
            None if d.nonfinite.is_some_and(|(nan, _)| nan > 0) => "(NaN)".into(),
            None if d.nonfinite.is_some() => "(infinity)".into(),
            None if d.channels == ["alpha"] => "(the alpha)".into(),
            None => "unknown".into(),
        },
        (Verdict::NotJudged, _) => format!("(depends on {})", t.set_aside_by.join(", ")),
        (Verdict::Fail, None) if !g.broken.is_empty() => "(did not finish)".into(),
        _ => String::new(),
    }
}

/// The grade as a table, with each failing term's worst pixel and diagnosis below it.
pub fn table(g: &Grade) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "litmus grade {} on {}\njudged {}: {} probes in {:.1} s\n",
        g.file.display(),
        g.device,
        g.profile,
        g.probes,
        g.seconds
    );
    let _ = writeln!(
        s,
        "{:<12} {:<10} {:>9} {:>10}  {:<28} mistake",
        "term", "verdict", "probes", "failing px", "worst pixel (yours / model)"
    );
    for t in &g.terms {
        let _ = writeln!(s, "{}", table_row(g, t));
    }
    for (name, status, metric) in &g.broken {
        let _ = writeln!(s, "\n{name}: {} ({metric})", status.name());
    }
    // The cost is said when it is flagged (always in the JSON).
    if let Some(c) = g.cost.as_ref().filter(|c| c.slow()) {
        let _ = writeln!(s, "\n{}", c.text());
    }
    if let Some(why) = &g.stopped {
        let _ = writeln!(s, "\n{why}: the terms not run earn nothing.");
    }
    if let Some(why) = &g.undiagnosed {
        let _ = writeln!(s, "\n{why}.");
    }
    if !g.broken.is_empty() {
        let _ = writeln!(
            s,
            "\nlight_and_material did not finish on these probes (an endless loop, or a crash in the driver): the grade stops here."
        );
    }
    for t in g.terms.iter().filter(|t| t.verdict == Verdict::Fail) {
        let _ = writeln!(s, "\n{}: {}", t.term, part_summary(t));
        if let Some(w) = &t.worst {
            let (yours, model) = px_pair(w.yours, w.model);
            let _ = writeln!(
                s,
                "  worst pixel ({}, {}) of {} ({}): yours {yours}, the model's {model}",
                w.x, w.y, w.case, w.probe,
            );
            for line in &w.model_terms {
                let _ = writeln!(s, "    {line}");
            }
        }
        if let Some(d) = diagnosis_of(g, t.term) {
            let _ = writeln!(s, "  {}", diagnosis_text(d));
        }
    }
    let aside: Vec<String> = g
        .terms
        .iter()
        .filter(|t| t.verdict != Verdict::Fail && !t.set_aside_by.is_empty())
        .map(|t| format!("{} (needs {})", t.term, t.set_aside_by.join(", ")))
        .collect();
    if !aside.is_empty() {
        let _ = writeln!(
            s,
            "\nset aside, as they also need a term that fails on its own: the probes of {}",
            aside.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\n{}",
        if g.pass() {
            "every term passes".to_string()
        } else {
            let failing: Vec<&str> = g
                .terms
                .iter()
                .filter(|t| t.verdict == Verdict::Fail)
                .map(|t| t.term)
                .collect();
            match failing.is_empty() {
                // Stopped, or a probe broken, before any term could fail.
                true => {
                    "no term fails, but not every term ran: the grade stopped first".to_string()
                }
                false => format!("failing: {}", failing.join(", ")),
            }
        }
    );
    s
}

/// A term's row of the table: verdict, probes, failing pixels, worst pixel, mistake.
fn table_row(g: &Grade, t: &TermResult) -> String {
    let probes = match t.verdict {
        Verdict::Fail => format!("{}/{}", t.failing_probes(), t.probes()),
        _ => t.probes().to_string(),
    };
    let worst = t
        .worst
        .as_ref()
        .map(|w| {
            let (y, m) = px_pair(w.yours, w.model);
            format!("{y} / {m}")
        })
        .unwrap_or_default();
    format!(
        "{:<12} {:<10} {:>9} {:>10}  {:<28} {}",
        t.term,
        verdict_word(t),
        probes,
        if t.verdict == Verdict::Fail {
            t.failing_pixels().to_string()
        } else {
            String::new()
        },
        worst,
        mistake_cell(g, t)
    )
}

/// "directional pass 36, point FAIL 20/36": each part of a failing term.
fn part_summary(t: &TermResult) -> String {
    t.parts
        .iter()
        .map(|p| match p.verdict {
            Verdict::Fail => format!(
                "{} FAIL ({} of {} probes)",
                p.part, p.failing_probes, p.probes
            ),
            v => format!("{} {} ({} probes)", p.part, v.name(), p.probes),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the diagnosis says, in a sentence.
pub(crate) fn diagnosis_text(d: &Diagnosis) -> String {
    match (d.mistake, d.summary) {
        (Some(m), Some(what)) => {
            let mut s = format!(
                "mistake: {m}: {what} (reproduces {:.1}% of the pixels that differ from the model's on {} probes; docs/mistakes.md#{m})",
                100.0 * d.reproduced,
                d.probes
            );
            if !d.also.is_empty() {
                s += &format!("; {} reproduce them as well", d.also.join(", "));
            }
            s
        }
        _ if d.nonfinite.is_some() => {
            let (nan, inf) = d.nonfinite.unwrap_or_default();
            let what = match (nan, inf) {
                (0, i) => format!("infinity at {i} of the worst probe's pixels"),
                (n, 0) => format!("NaN (not a number) at {n} of the worst probe's pixels"),
                (n, i) => format!("NaN (not a number) at {n} of the worst probe's pixels and infinity at {i}"),
            };
            format!(
                "light_and_material returns {what}: an 8-bit image shows a NaN as 0 and an infinity as 255, so the pixels above are not what it computed; a NaN comes of 0/0, sqrt or log of a negative number, pow of a negative base, normalize of a zero vector; the model's numbers at the worst pixel (its n, v and terms) are the inputs to follow"
            )
        }
        _ if d.channels == ["alpha"] => {
            "the colors agree with the model's; only the alpha differs: the model's alpha is the material's diffuse alpha (material.diffuse.a, d_mat's fourth value), whatever the lights".to_string()
        }
        _ => {
            let closest = d
                .closest
                .map(|(m, r)| {
                    format!(
                        " (the closest, {m}, reproduces {:.1}% on {} probes)",
                        100.0 * r,
                        d.probes
                    )
                })
                .unwrap_or_default();
            format!(
                "no catalogued mistake reproduces these pixels ({} differ{}): {} of the catalogue tried{closest}; the pixels above are the place to look",
                d.channels.join(", "),
                if d.channels.len() == 1 { "s" } else { "" },
                d.candidates
            )
        }
    }
}

/// The grade as JSON.
pub fn json(g: &Grade) -> serde_json::Value {
    let terms: Vec<serde_json::Value> = g
        .terms
        .iter()
        .map(|t| {
            json!({
                "term": t.term,
                "pass": match t.verdict {
                    Verdict::Pass | Verdict::Untested => json!(true),
                    Verdict::Fail => json!(false),
                    Verdict::NotJudged | Verdict::NotRun => serde_json::Value::Null,
                },
                "verdict": t.verdict.name(),
                "probes": t.probes(),
                "failing_probes": t.failing_probes(),
                "failing_pixels": t.failing_pixels(),
                "set_aside_by": t.set_aside_by,
                "parts": t.parts.iter().map(|p| json!({
                    "part": p.part,
                    "pass": p.verdict != Verdict::Fail,
                    "verdict": p.verdict.name(),
                    "probes": p.probes,
                    "failing_probes": p.failing_probes,
                    "set_aside": p.set_aside,
                    "failing_pixels": p.failing_pixels,
                })).collect::<Vec<_>>(),
                "worst": t.worst,
            })
        })
        .collect();
    let diagnosis: Vec<serde_json::Value> = g
        .diagnosis
        .iter()
        .map(|d| {
            json!({
                "term": d.term,
                "mistake": d.mistake,
                "summary": d.summary,
                "reproduced": d.reproduced,
                "closest": d.closest.map(|(m, r)| json!({"mistake": m, "reproduced": r})),
                "also": d.also,
                "candidates": d.candidates,
                "probes": d.probes,
                "channels": d.channels,
                "nonfinite": d.nonfinite.map(|(nan, inf)| json!({"nan_pixels": nan, "infinite_pixels": inf})),
            })
        })
        .collect();
    json!({
        "file": g.file.display().to_string(),
        "device": g.device,
        "profile": g.profile,
        "probes": g.probes,
        "seconds": g.seconds,
        "pass": g.pass(),
        "terms": terms,
        "diagnosis": diagnosis,
        "broken": g.broken.iter().map(|(n, s, m)| json!({"probe": n, "status": s.name(), "metric": m})).collect::<Vec<_>>(),
        "stopped": g.stopped,
        "undiagnosed": g.undiagnosed,
        "cost": g.cost.as_ref().map(|c| json!({
            "probes": c.probes,
            "seconds": c.seconds,
            "litmus_seconds": c.litmus_seconds,
            "timestamps": c.timestamps,
            "slowest": {"probe": c.slowest.0, "seconds": c.slowest.1},
            "litmus_slowest": {"probe": c.litmus_slowest.0, "seconds": c.litmus_slowest.1},
            "ratio": c.ratio(),
            "slow": c.slow(),
            "loop_cap": c.loop_cap,
            "loop_limit": c.limited.as_ref().map(|l| l.iter().map(|(p, px)| json!({"probe": p, "pixels": px})).collect::<Vec<_>>()),
            "capped": c.capped(),
        })),
    })
}

pub(crate) fn esc(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The folder of a probe's images in whichever run drew it (a failing probe's only).
fn images_of(g: &Grade, probe: &str) -> Option<PathBuf> {
    g.runs
        .iter()
        .map(|r| image_dir(r, probe))
        .find(|d| d.join("result.png").is_file())
}

/// `--html DIR`: index.html with every failing term's pictures and its explained pixel.
pub fn html(g: &Grade, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("--html {}: cannot create: {e}", dir.display())))?;
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>litmus grade {}</h1>\n<p>{} &middot; judged {} &middot; {} probes in {:.1} s &middot; <b>{}</b></p>\n<table>\n<tr><th>term</th><th>verdict</th><th>probes</th><th>failing pixels</th><th>mistake</th></tr>\n",
        esc(&g.file.display().to_string()),
        esc(&g.device),
        esc(&g.profile),
        g.probes,
        g.seconds,
        if g.pass() {
            "every term passes"
        } else {
            "failing"
        }
    );
    for t in &g.terms {
        let _ = writeln!(
            body,
            "<tr class=\"{}\"><td><a href=\"#{}\">{}</a></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            t.verdict.name(),
            t.term,
            t.term,
            verdict_word(t),
            t.probes(),
            t.failing_pixels(),
            esc(&mistake_cell(g, t))
        );
    }
    body.push_str("</table>\n");
    for t in g.terms.iter().filter(|t| t.verdict == Verdict::Fail) {
        let _ = writeln!(
            body,
            "<h2 id=\"{}\">{}: {}</h2>",
            t.term,
            t.term,
            esc(&part_summary(t))
        );
        let parts: Vec<String> = all_parts()
            .filter(|p| p.term == t.term)
            .map(|p| format!("<b>{}</b>: {}", p.part, esc(p.what)))
            .collect();
        let _ = writeln!(body, "<p>{}</p>", parts.join("; "));
        if let (Some(w), Some(probe)) = (&t.worst, &t.worst_probe) {
            let cells = figures(g, t, probe, dir)?;
            body.push_str("<div class=\"row\">");
            for (src, caption) in &cells {
                let _ = write!(
                    body,
                    "<figure><img src=\"{}\" width=\"288\"><figcaption>{}</figcaption></figure>",
                    esc(src),
                    esc(caption)
                );
            }
            body.push_str("</div>\n");
            let (yours, model) = px_pair(w.yours, w.model);
            let _ = writeln!(
                body,
                "<p>Worst pixel ({}, {}) of <code>{}</code> (probe <code>{}</code>): yours {}, the model's {}</p>\n<pre>{}</pre>",
                w.x,
                w.y,
                esc(&w.case),
                esc(&w.probe),
                yours,
                model,
                esc(&w.model_terms.join("\n"))
            );
        }
        if let Some(d) = diagnosis_of(g, t.term) {
            let _ = writeln!(body, "<p>{}</p>", esc(&diagnosis_text(d)));
        }
    }
    let page = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>litmus grade</title>\n<style>body{{font-family:sans-serif;margin:2em;max-width:70em}} table{{border-collapse:collapse}} td,th{{padding:.2em .8em;border-bottom:1px solid #ccc;text-align:left}} tr.fail td{{background:#fdd}} tr.not_judged td{{color:#888}} .row{{display:flex;gap:1em;flex-wrap:wrap}} figure{{margin:0}} img{{image-rendering:pixelated;border:1px solid #999}} pre{{background:#f4f4f4;padding:.6em}}</style></head>\n<body>\n{body}</body></html>\n"
    );
    write_atomic(&dir.join("index.html"), page.as_bytes())
}

/// The pictures of a failing term's worst probe, copied into `dir`: yours, the model's, their
/// difference, and the diagnosed mistake's (file name, caption).
pub(crate) fn figures(
    g: &Grade,
    t: &TermResult,
    probe: &str,
    dir: &Path,
) -> Result<Vec<(String, String)>> {
    let mut cells = Vec::new();
    if let Some(src) = images_of(g, probe) {
        for (file, caption) in [
            ("result.png", "yours"),
            ("reference.png", "the model's"),
            ("diff.png", "difference"),
        ] {
            let name = format!("{}-{file}", t.term);
            copy(&src.join(file), &dir.join(&name))?;
            cells.push((name, caption.to_string()));
        }
    }
    if let Some(m) = diagnosis_of(g, t.term).and_then(|d| d.mistake) {
        let theirs = format!("{probe}@{m}");
        let name = format!("{}-mistake.png", t.term);
        match images_of(g, &theirs) {
            Some(src) => {
                copy(&src.join("result.png"), &dir.join(&name))?;
                cells.push((name, format!("the mistake {m}")));
            }
            None => cells.push((
                format!("{}-reference.png", t.term),
                format!("the mistake {m} (as the model's here)"),
            )),
        }
    }
    Ok(cells)
}

fn copy(from: &Path, to: &Path) -> Result<()> {
    let bytes = std::fs::read(from)
        .map_err(|e| Error::runtime(format!("{}: cannot read: {e}", from.display())))?;
    write_atomic(to, &bytes)
}

/// The catalogue as `litmus grade --catalogue` prints it.
pub fn catalogue() -> String {
    let mut s = String::from(
        "The catalogue of known mistakes (docs/mistakes.md; `litmus render --mistake NAME` draws one):\n\n",
    );
    for m in mutant::SHADER_MUTANTS {
        let place = match m.place {
            mutant::Place::Function => "in the function",
            mutant::Place::Stage => "in litmus's stages",
        };
        let _ = writeln!(
            s,
            "{:<24} {:<20} {:<24} {}",
            m.name,
            place,
            m.terms.join(", "),
            m.summary
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grade::{PartResult, Pixel};

    fn term(term: &'static str, verdict: Verdict, failing: usize) -> TermResult {
        TermResult {
            term,
            verdict,
            parts: vec![PartResult {
                part: "all",
                verdict,
                probes: 10,
                failing_probes: failing,
                set_aside: 0,
                failing_pixels: 100 * failing as u64,
            }],
            set_aside_by: if verdict == Verdict::NotJudged {
                vec!["specular"]
            } else {
                Vec::new()
            },
            worst: (failing > 0).then(|| Pixel {
                case: "litmus.lighting.term.all.phong".into(),
                probe: "probe.specular.directional.infinite.one.litmus.lighting.term.all.phong"
                    .into(),
                x: 40,
                y: 30,
                yours: [9, 8, 7, 255],
                model: [90, 80, 70, 255],
                diff: 81,
                model_terms: vec!["Phong: lit at the pixel".into()],
            }),
            worst_probe: None,
        }
    }

    /// A row a term, the failing one with its counts, worst pixel and mistake, the one it
    /// sets aside saying so; then the details of the failing term and the verdict.
    #[test]
    fn the_table_reads_at_a_glance() {
        let g = Grade {
            file: "mine.glsl".into(),
            device: "llvmpipe".into(),
            profile: "lavapipe (exact)".into(),
            probes: 30,
            seconds: 1.5,
            terms: vec![
                term("diffuse", Verdict::Pass, 0),
                term("specular", Verdict::Fail, 4),
                term("viewer", Verdict::NotJudged, 0),
            ],
            diagnosis: vec![Diagnosis {
                term: "specular",
                mistake: Some("reflection_vector"),
                summary: Some("Phong's reflection vector"),
                reproduced: 0.995,
                closest: None,
                also: Vec::new(),
                candidates: 8,
                probes: 12,
                channels: vec!["red", "green", "blue"],
                nonfinite: None,
            }],
            broken: Vec::new(),
            runs: Vec::new(),
            stopped: None,
            undiagnosed: None,
            cost: None,
        };
        let t = table(&g);
        let rows: Vec<&str> = t
            .lines()
            .filter(|l| l.starts_with(['d', 's', 'v']))
            .collect();
        assert_eq!(
            rows[0].split_whitespace().collect::<Vec<_>>(),
            ["diffuse", "pass", "10"]
        );
        assert_eq!(
            rows[1].split_whitespace().collect::<Vec<_>>(),
            [
                "specular",
                "FAIL",
                "4/10",
                "400",
                "(9,",
                "8,",
                "7)",
                "/",
                "(90,",
                "80,",
                "70)",
                "reflection_vector"
            ]
        );
        assert!(
            rows[2].starts_with("viewer       not judged")
                && rows[2].ends_with("(depends on specular)")
        );
        assert!(
            t.contains("  worst pixel (40, 30) of litmus.lighting.term.all.phong"),
            "{t}"
        );
        assert!(t.contains("mistake: reflection_vector: Phong's reflection vector (reproduces 99.5% of the pixels that differ from the model's on 12 probes"), "{t}");
        assert!(t.trim_end().ends_with("failing: specular"), "{t}");
        let j = json(&g);
        assert_eq!(j["pass"], false);
        assert_eq!(j["terms"][1]["term"], "specular");
        assert_eq!(j["terms"][2]["pass"], serde_json::Value::Null);
        assert_eq!(j["diagnosis"][0]["mistake"], "reflection_vector");
    }

    /// A grade the time limit stopped with no term failing ends by saying so, not with an
    /// empty list of failing terms.
    #[test]
    fn a_grade_stopped_before_any_term_failed_says_so() {
        let g = Grade {
            file: "mine.glsl".into(),
            device: "llvmpipe".into(),
            profile: "lavapipe (exact)".into(),
            probes: 20,
            seconds: 60.0,
            terms: vec![
                term("diffuse", Verdict::Pass, 0),
                term("specular", Verdict::NotRun, 0),
            ],
            diagnosis: Vec::new(),
            broken: Vec::new(),
            runs: Vec::new(),
            stopped: Some(
                "the time limit (60 s) ended the grade before 10 of 20 probes ran".into(),
            ),
            undiagnosed: None,
            cost: None,
        };
        let t = table(&g);
        assert!(
            t.trim_end()
                .ends_with("no term fails, but not every term ran: the grade stopped first"),
            "{t}"
        );
        assert!(!t.contains("failing: \n"), "{t}");
    }
}
