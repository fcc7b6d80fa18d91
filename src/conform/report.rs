//! The run's outputs, all generated from one list of rows so a full run and a merge of shards
//! write the same bytes: results.csv, failures.csv (deqp-runner's baseline format), junit.xml,
//! summary.json and report.html.

use std::collections::BTreeMap;
use std::path::Path;

use super::Status;
use super::worker::{CAPTION_FILE, image_dir};
use crate::error::{Error, Result};
use crate::pixels::write_atomic;

/// One case's final result.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The case's name.
    pub case: String,
    /// Its status, after the baseline.
    pub status: Status,
    /// The status before the baseline was applied (Fail, Crash, Timeout for an ExpectedFail).
    pub(crate) raw: Status,
    /// Its wall time.
    pub seconds: f64,
    /// The device's time for its frame (timestamps), when the device has them; not written to
    /// the results files.
    pub gpu_seconds: Option<f64>,
    /// The failure's measure in one line, empty on a pass.
    pub metric: String,
}

/// What the outputs say about the run besides the rows.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Meta {
    /// The device's name.
    pub device: String,
    /// The `--filter` patterns the run was given.
    pub filters: Vec<String>,
    /// The baseline file the statuses were compared with.
    pub baseline: Option<String>,
    /// "K/N" for a shard, None for a whole run (or a merge).
    pub shard: Option<String>,
    /// Errors outside any case: a worker whose device creation or teardown drew validation
    /// messages or leaked. Any makes the run fail.
    pub errors: Vec<String>,
    /// Wall-clock seconds of the run, reruns included (a merge: its longest part's, since
    /// shards run side by side).
    pub(crate) wall_s: f64,
    /// How the workers judged (the profile their greeting named).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) profile: Option<String>,
}

/// The metric column carries the raw status when it differs, e.g. "Fail: max_diff=3 ...".
fn metric_column(r: &Row) -> String {
    if r.raw != r.status && r.raw != Status::Pass {
        format!("{}: {}", r.raw.name(), r.metric)
    } else {
        r.metric.clone()
    }
}

/// A results.csv record as the `csv` crate writes and reads it (its quoting rules: a field with a
/// comma, quote or line break is quoted, quotes doubled).
#[derive(serde::Serialize, serde::Deserialize)]
struct CsvRow {
    case: String,
    status: String,
    duration: String,
    metric: String,
}

const RESULTS_HEADER: [&str; 4] = ["case", "status", "duration", "metric"];

/// `results.csv` as deqp-runner writes it: `case,status,seconds` per line.
pub fn results_csv(rows: &[Row]) -> String {
    // The header is written by hand so a run of no cases still has one.
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(RESULTS_HEADER).expect("writing to memory");
    for r in rows {
        w.serialize(CsvRow {
            case: r.case.clone(),
            status: r.status.name().into(),
            duration: format!("{:.3}", r.seconds),
            metric: metric_column(r),
        })
        .expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8 fields")
}

/// Read a results.csv back (for `conform merge` and `conform diff`).
pub fn parse_results(text: &str, file: &str) -> Result<Vec<Row>> {
    let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header_ok = reader
        .headers()
        .is_ok_and(|h| h.iter().eq(RESULTS_HEADER.iter().copied()));
    if !header_ok {
        return Err(Error::input(format!(
            "{file}:1: expected the header case,status,duration,metric"
        )));
    }
    let mut rows = Vec::new();
    let headers = csv::StringRecord::from(RESULTS_HEADER.to_vec());
    let mut record = csv::StringRecord::new();
    loop {
        let bad = |line: u64| {
            Error::input(format!(
                "{file}:{line}: expected case,status,duration,metric"
            ))
        };
        let next_line = reader.position().line() + 1;
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(bad(e.position().map_or(next_line, |p| p.line()))),
        }
        let line = record.position().map_or(next_line, |p| p.line());
        let f: CsvRow = record.deserialize(Some(&headers)).map_err(|_| bad(line))?;
        let status = Status::parse(&f.status).ok_or_else(|| bad(line))?;
        let seconds: f64 = f.duration.parse().map_err(|_| bad(line))?;
        let (raw, metric) = match f.metric.split_once(": ") {
            // The raw status a baseline changed: a failure, or the Skip of an improvement.
            Some((p, rest))
                if status != Status::Pass
                    && Status::parse(p).is_some_and(|s| s.is_failure() || s == Status::Skip) =>
            {
                (Status::parse(p).expect("checked"), rest.to_string())
            }
            _ => (status, f.metric.clone()),
        };
        rows.push(Row {
            case: f.case,
            status,
            raw,
            seconds,
            gpu_seconds: None,
            metric,
        });
    }
    Ok(rows)
}

/// deqp-runner's failures.csv: `case,Status` for every case that failed (not flakes), raw status.
pub fn failures_csv(rows: &[Row]) -> String {
    let mut s = String::new();
    for r in rows
        .iter()
        .filter(|r| r.raw.is_failure() && r.status != Status::Flake)
    {
        s += &format!("{},{}\n", r.case, r.raw.name());
    }
    s
}

/// Text escaped for HTML (quick-xml's escaping: & < > ' ").
fn html(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The JUnit element of one case's outcome (None: a pass) and its message.
fn junit_outcome(r: &Row) -> Option<(&'static str, String)> {
    Some(match r.status {
        Status::Pass => return None,
        Status::Fail => ("failure", r.metric.clone()),
        Status::UnexpectedPass => (
            "failure",
            format!("unexpected pass: listed in the baseline; {}", r.metric),
        ),
        Status::UnexpectedImprovement => (
            "failure",
            format!(
                "unexpected improvement: better than the baseline lists; {}",
                metric_column(r)
            ),
        ),
        Status::Crash | Status::Timeout => ("error", format!("{}: {}", r.status.name(), r.metric)),
        Status::Skip => ("skipped", r.metric.clone()),
        Status::ExpectedFail | Status::Flake => (
            "system-out",
            format!("{}: {}", r.status.name(), metric_column(r)),
        ),
    })
}

/// junit.xml, as CI systems read it (GitLab's test reports, Jenkins): one testsuite, a
/// testcase a case (class: the name up to its last dot), written by quick-xml, which escapes.
pub fn junit_xml(rows: &[Row]) -> String {
    use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
    let count = |f: &dyn Fn(Status) -> bool| rows.iter().filter(|r| f(r.status)).count();
    let failures = count(&|s| {
        matches!(
            s,
            Status::Fail | Status::UnexpectedPass | Status::UnexpectedImprovement
        )
    });
    let errors = count(&|s| matches!(s, Status::Crash | Status::Timeout));
    let skipped = count(&|s| s == Status::Skip);
    let time: f64 = rows.iter().map(|r| r.seconds).sum();
    let mut w = quick_xml::Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut put = |e: Event| w.write_event(e).expect("writing to memory");
    put(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    put(Event::Start(BytesStart::new("testsuites")));
    let (tests, failures, errors, skipped, time) = (
        rows.len().to_string(),
        failures.to_string(),
        errors.to_string(),
        skipped.to_string(),
        format!("{time:.3}"),
    );
    put(Event::Start(BytesStart::new("testsuite").with_attributes(
        [
            ("name", "litmus"),
            ("tests", tests.as_str()),
            ("failures", failures.as_str()),
            ("errors", errors.as_str()),
            ("skipped", skipped.as_str()),
            ("time", time.as_str()),
        ],
    )));
    for r in rows {
        let (class, name) = r.case.rsplit_once('.').unwrap_or(("litmus", &r.case));
        let seconds = format!("{:.3}", r.seconds);
        let case = BytesStart::new("testcase").with_attributes([
            ("classname", class),
            ("name", name),
            ("time", seconds.as_str()),
        ]);
        match junit_outcome(r) {
            None => put(Event::Empty(case)),
            Some((element, message)) => {
                put(Event::Start(case));
                if element == "system-out" {
                    put(Event::Start(BytesStart::new(element)));
                    put(Event::Text(BytesText::new(&message)));
                    put(Event::End(BytesEnd::new(element)));
                } else {
                    let e =
                        BytesStart::new(element).with_attributes([("message", message.as_str())]);
                    put(Event::Empty(e));
                }
                put(Event::End(BytesEnd::new("testcase")));
            }
        }
    }
    put(Event::End(BytesEnd::new("testsuite")));
    put(Event::End(BytesEnd::new("testsuites")));
    String::from_utf8(w.into_inner()).expect("UTF-8") + "\n"
}

/// How many cases have each status, by status name.
pub fn counts(rows: &[Row]) -> BTreeMap<&'static str, usize> {
    let mut c: BTreeMap<&'static str, usize> = Status::ALL.iter().map(|s| (s.name(), 0)).collect();
    for r in rows {
        *c.entry(r.status.name()).or_default() += 1;
    }
    c
}

/// Whether the run passes: no failure, crash or timeout the baseline does not expect.
pub fn ok(rows: &[Row], meta: &Meta) -> bool {
    meta.errors.is_empty() && !rows.iter().any(|r| r.status.is_unexpected())
}

/// `summary.json`: the counts, the device and each case that did not pass.
pub fn summary_json(rows: &[Row], meta: &Meta) -> String {
    let v = serde_json::json!({
        "device": meta.device,
        "cases": rows.len(),
        "counts": counts(rows),
        "ok": ok(rows, meta),
        "errors": meta.errors,
        // The run's wall clock, as the progress line shows it; the cases' own times summed
        // (they overlap, one per worker) beside it.
        "duration_s": (meta.wall_s * 1000.0).round() / 1000.0,
        "cases_duration_s": (rows.iter().map(|r| r.seconds).sum::<f64>() * 1000.0).round() / 1000.0,
        "filters": meta.filters,
        "baseline": meta.baseline,
        "shard": meta.shard,
    });
    serde_json::to_string_pretty(&v).expect("JSON") + "\n"
}

/// Whether a case has images in the output directory.
fn has_images(out: &Path, case: &str) -> bool {
    let d = image_dir(out, case);
    ["reference.png", "result.png", "diff.png"]
        .iter()
        .all(|f| d.join(f).is_file())
}

/// Each case with images, failures first then the rest by name: reference, result, difference.
fn image_sections(rows: &[Row], out: &Path) -> String {
    // Failures first, then the rest, each by name.
    let mut s = String::new();
    let mut with_images: Vec<&Row> = rows.iter().filter(|r| has_images(out, &r.case)).collect();
    with_images.sort_by_key(|r| (!r.status.is_unexpected(), r.case.clone()));
    if !with_images.is_empty() {
        s += "<h2>Images: reference, result (device), difference</h2>\n";
        for r in with_images {
            let d = format!("images/{}", r.case);
            // What the reference is, as the worker wrote it (older runs: the CPU model).
            let caption = std::fs::read_to_string(image_dir(out, &r.case).join(CAPTION_FILE))
                .unwrap_or_else(|_| "CPU model".into());
            s += &format!(
                "<section id=\"{c}\" data-status=\"{st}\"><h3>{c} <span class=\"{st}\">{st}</span></h3>\n\
<div class=\"row\"><figure><img src=\"{d}/reference.png\" alt=\"reference\"><figcaption>reference ({caption})</figcaption></figure>\
<figure><img src=\"{d}/result.png\" alt=\"result\"><figcaption>result (device)</figcaption></figure>\
<figure><img src=\"{d}/diff.png\" alt=\"difference\"><figcaption>difference: blue 1, cyan 2, green 3-4, yellow 5-16, red more, magenta coverage</figcaption></figure></div></section>\n",
                c = html(&r.case),
                st = r.status.name(),
                caption = html(caption.trim()),
            );
        }
    }
    s
}

/// `report.html`: the counts and each case's row, with its images (paths relative to `out`).
pub fn report_html(rows: &[Row], meta: &Meta, out: &Path) -> String {
    let c = counts(rows);
    let mut s = String::from(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>litmus conformance</title>\n<style>\n\
body{font:14px system-ui,sans-serif;margin:2em;color:#222}h1{font-size:1.4em}\
table{border-collapse:collapse}td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}\
td.m{font-family:monospace;font-size:12px}\
.Pass{color:#1a7f37}.Fail,.Crash,.Timeout,.UnexpectedPass,.UnexpectedImprovement{color:#c62828;font-weight:bold}.Skip{color:#777}.ExpectedFail,.Flake{color:#b26a00}\
button{margin:0 4px 8px 0}button.on{background:#333;color:#fff}\
figure{margin:0}.row{display:flex;gap:12px;flex-wrap:wrap}img{width:240px;image-rendering:pixelated;border:1px solid #ccc}figcaption{max-width:240px;font-size:12px}\
section{margin-top:1.5em}\n</style></head><body>\n",
    );
    s += &format!(
        "<h1>litmus conformance: {} cases on {}</h1>\n<p id=\"totals\">",
        rows.len(),
        html(&meta.device)
    );
    let parts: Vec<String> = c
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| format!("<span class=\"{k}\">{k} {n}</span>"))
        .collect();
    s += &parts.join(" &middot; ");
    s += &format!(
        "</p>\n<p>{}{}{}</p>\n",
        if ok(rows, meta) {
            "Nothing unexpected."
        } else {
            "<b class=\"Fail\">Unexpected results.</b>"
        },
        meta.baseline
            .as_ref()
            .map(|b| format!(" Baseline: {}.", html(b)))
            .unwrap_or_default(),
        if meta.filters.is_empty() {
            String::new()
        } else {
            format!(" Filters: {}.", html(&meta.filters.join(" ")))
        }
    );
    for e in &meta.errors {
        s += &format!("<p class=\"Fail\">Run error: {}</p>\n", html(e));
    }
    s += "<div id=\"filters\"><button class=\"on\" data-status=\"all\">all</button>";
    for (k, n) in c.iter().filter(|(_, n)| **n > 0) {
        s += &format!("<button data-status=\"{k}\">{k} ({n})</button>");
    }
    s += "</div>\n<table id=\"results\"><thead><tr><th>case</th><th>status</th><th>seconds</th><th>metric</th></tr></thead><tbody>\n";
    for r in rows {
        let link = if has_images(out, &r.case) {
            format!("<a href=\"#{0}\">{0}</a>", html(&r.case))
        } else {
            html(&r.case)
        };
        s += &format!(
            "<tr data-status=\"{st}\"><td>{link}</td><td class=\"{st}\">{st}</td><td>{:.3}</td><td class=\"m\">{}</td></tr>\n",
            r.seconds,
            html(&metric_column(r)),
            st = r.status.name()
        );
    }
    s += "</tbody></table>\n";
    s += &image_sections(rows, out);
    s += "<script>\nfor (const b of document.querySelectorAll('#filters button')) b.onclick = () => {\n\
  for (const o of document.querySelectorAll('#filters button')) o.classList.toggle('on', o === b);\n\
  const want = b.dataset.status;\n\
  for (const e of document.querySelectorAll('tr[data-status], section[data-status]'))\n\
    e.style.display = (want === 'all' || e.dataset.status === want) ? '' : 'none';\n};\n\
window.addEventListener('load', () => {\n\
  const imgs = [...document.images];\n\
  document.body.dataset.imagesLoaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length + '/' + imgs.length;\n});\n</script>\n</body></html>\n";
    s
}

/// Write every output file into `out`, each atomically.
pub fn write_all(out: &Path, rows: &[Row], meta: &Meta) -> Result<()> {
    write_atomic(&out.join("results.csv"), results_csv(rows).as_bytes())?;
    write_atomic(&out.join("failures.csv"), failures_csv(rows).as_bytes())?;
    write_atomic(&out.join("junit.xml"), junit_xml(rows).as_bytes())?;
    write_atomic(
        &out.join("summary.json"),
        summary_json(rows, meta).as_bytes(),
    )?;
    write_atomic(
        &out.join("report.html"),
        report_html(rows, meta, out).as_bytes(),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: &str, status: Status, raw: Status, metric: &str) -> Row {
        Row {
            case: case.into(),
            status,
            raw,
            seconds: 0.25,
            gpu_seconds: None,
            metric: metric.into(),
        }
    }

    #[test]
    fn results_round_trip_through_csv() {
        let rows = vec![
            row("litmus.a", Status::Pass, Status::Pass, "max_diff=0"),
            row(
                "litmus.b",
                Status::ExpectedFail,
                Status::Fail,
                "max_diff=9, with \"quotes\"",
            ),
            row(
                "litmus.c",
                Status::Timeout,
                Status::Timeout,
                "no answer within 2 s",
            ),
        ];
        let text = results_csv(&rows);
        assert!(
            text.contains(
                "litmus.b,ExpectedFail,0.250,\"Fail: max_diff=9, with \"\"quotes\"\"\"\n"
            )
        );
        assert_eq!(parse_results(&text, "r.csv").unwrap(), rows);
        // A bad record is reported at its line; a file of another kind at its header.
        let bad = "case,status,duration,metric\nlitmus.a,Pass,0.1,x\nlitmus.b,Nope,0.1,y\n";
        let e = parse_results(bad, "r.csv").unwrap_err().to_string();
        assert_eq!(e, "r.csv:3: expected case,status,duration,metric");
        let e = parse_results("case,Fail\n", "f.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.csv:1: expected the header"), "{e}");
        let e = parse_results("case,status,duration,metric\na,Pass,0.1\n", "r.csv");
        assert_eq!(
            e.unwrap_err().to_string(),
            "r.csv:2: expected case,status,duration,metric"
        );
        assert_eq!(failures_csv(&rows), "litmus.b,Fail\nlitmus.c,Timeout\n");
        // failures.csv reads back as a baseline with each case's raw status.
        let baseline = crate::conform::status::parse_baseline(&failures_csv(&rows), "f.csv");
        assert_eq!(
            baseline.unwrap().into_iter().collect::<Vec<_>>(),
            [
                ("litmus.b".to_string(), Status::Fail),
                ("litmus.c".to_string(), Status::Timeout)
            ]
        );
        let j = junit_xml(&rows);
        assert!(j.contains("tests=\"3\" failures=\"0\" errors=\"1\" skipped=\"0\""));
        assert!(j.contains("<testcase classname=\"litmus\" name=\"a\" time=\"0.250\"/>"));
        assert!(
            j.contains(
                "<system-out>ExpectedFail: Fail: max_diff=9, with &quot;quotes&quot;</system-out>"
            ),
            "{j}"
        );
        assert!(
            j.contains("<error message=\"Timeout: no answer within 2 s\"/>"),
            "{j}"
        );
    }
}
