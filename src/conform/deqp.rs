//! `litmus deqp`: the suite behind dEQP's command line and outputs, so Mesa CI's runner
//! (deqp-runner) drives litmus exactly as it drives `deqp-vk`: the cases a caselist file or a
//! `--deqp-case` pattern names, run one after another in this process on one device (a crash
//! takes the process down, as deqp-runner expects of dEQP), each announced on stdout as
//! `Test case 'NAME'..` and ended by its status line (`  Pass (...)`), logged to a QPA file
//! (`#beginTestCaseResult`, the `<TestCaseResult>` XML with the case's parameters, figures and,
//! for a failure, its images as base64 PNGs), and `DONE!` with the totals.
//!
//! The cases are the conformance runner's (cases.rs, suite.rs) and are judged by the same
//! worker code (worker.rs); only the protocol differs. `PREFIX.info.renderer`, `.version` and
//! `.extensions` answer deqp-runner's driver guard.
//!
//! Run by Mesa's deqp-runner as it runs `deqp-vk` (`litmus deqp` is its command line):
//!
//! ```text
//! deqp-runner run --deqp litmus --caselist cases.txt --output out -- deqp
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use base64::Engine;
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};

use super::Status;
use super::cases::Case;
use super::worker::{ImageMode, Worker, WorkerDesc};
use crate::backend::GpuOptions;
use crate::error::{Error, Result};
use crate::judge::Judge;

/// dEQP's `--deqp-runmode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunMode {
    /// Run each case, as `deqp-runner run` asks.
    Execute,
    /// Write the case list to `PREFIX-cases.txt` in the current folder, as dEQP does.
    TxtCaselist,
}

/// What `litmus deqp` was asked, dEQP's options and litmus's own.
#[derive(Clone, Debug)]
pub struct DeqpOptions {
    /// Files listing the cases to run (`--caselist`), one name per line.
    pub caselist_files: Vec<PathBuf>,
    /// `--deqp-case` patterns (`*` matches any run of characters; a comma separates several).
    pub patterns: Vec<String>,
    /// The QPA log (dEQP's default: TestResults.qpa).
    pub log: Option<PathBuf>,
    /// Flush the log after every case, so a crash loses nothing.
    pub flush: bool,
    /// Failures' images in the log.
    pub images: bool,
    /// Whether to list the cases or run them.
    pub runmode: RunMode,
    /// How images are compared with the model's.
    pub judge: Judge,
    /// A second device to judge against instead of the CPU model.
    pub reference: Option<GpuOptions>,
    /// User suites whose cases join the built-in ones.
    pub suites: Vec<PathBuf>,
    /// Whether the built-in cases are offered.
    pub builtin: bool,
    /// The command line, for the log's session info.
    pub command_line: String,
}

/// The info "cases" deqp-runner asks about before a run, for any case prefix.
const INFO: [&str; 3] = ["renderer", "version", "extensions"];

fn info_case(name: &str) -> Option<&'static str> {
    let (prefix, rest) = name.split_once('.')?;
    if prefix.is_empty() || prefix.contains('*') {
        return None;
    }
    let what = rest.strip_prefix("info.")?;
    INFO.iter().find(|i| **i == what).copied()
}

/// dEQP's case pattern: `*` matches any run of characters (dots too).
pub fn pattern_matches(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || !name[first.len()..].ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for p in &parts[1..parts.len() - 1] {
        match rest.find(p) {
            Some(i) => rest = &rest[i + p.len()..],
            None => return false,
        }
    }
    true
}

/// The names to run, in order: the caselist files' lines, then the cases the patterns match
/// (the whole suite without either), each once. Names no case has are kept (they fail).
fn selected(o: &DeqpOptions, all: &[Case]) -> Result<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    for f in &o.caselist_files {
        let text =
            crate::files::read_option_text("--deqp-caselist-file", f, crate::files::Kind::List)?;
        names.extend(
            text.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(String::from),
        );
    }
    let patterns: Vec<&str> = o
        .patterns
        .iter()
        .flat_map(|p| p.split(','))
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect();
    for p in &patterns {
        if info_case(p).is_some() {
            names.push(p.to_string());
            continue;
        }
        names.extend(
            all.iter()
                .filter(|c| pattern_matches(p, &c.name))
                .map(|c| c.name.clone()),
        );
    }
    if o.caselist_files.is_empty() && patterns.is_empty() {
        names = all.iter().map(|c| c.name.clone()).collect();
    }
    let mut seen = std::collections::HashSet::new();
    names.retain(|n| seen.insert(n.clone()));
    Ok(names)
}

/// `--deqp-runmode=txt-caselist`: `PREFIX-cases.txt` with dEQP's GROUP and TEST lines.
fn write_caselist(names: &[String]) -> Result<PathBuf> {
    let prefix = names
        .first()
        .and_then(|n| n.split('.').next())
        .unwrap_or("litmus")
        .to_string();
    let mut text = String::new();
    let mut groups: Vec<String> = Vec::new();
    for n in names {
        let parts: Vec<&str> = n.split('.').collect();
        for k in 1..parts.len() {
            let g = parts[..k].join(".");
            if !groups.contains(&g) {
                text += &format!("GROUP: {g}\n");
                groups.push(g);
            }
        }
        text += &format!("TEST: {n}\n");
    }
    let path = PathBuf::from(format!("{prefix}-cases.txt"));
    crate::pixels::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// The QPA log: dEQP's session lines around one XML document per case.
struct Qpa {
    out: Box<dyn Write>,
    flush: bool,
    path: PathBuf,
}

fn xml_error(e: impl std::fmt::Display) -> Error {
    Error::runtime(format!("writing the QPA log: {e}"))
}

impl Qpa {
    fn open(path: &Path, flush: bool, device: &str, command_line: &str) -> Result<Qpa> {
        let file = std::fs::File::create(path).map_err(|e| {
            Error::input(format!(
                "--deqp-log-filename {}: cannot create: {e}",
                path.display()
            ))
        })?;
        let mut q = Qpa {
            out: Box::new(std::io::BufWriter::new(file)),
            flush,
            path: path.to_path_buf(),
        };
        let version = env!("CARGO_PKG_VERSION");
        let quoted = |s: &str| s.replace('"', "'");
        let head = format!(
            "#sessionInfo releaseName litmus-{version}\n#sessionInfo releaseId 0x{:08x}\n#sessionInfo targetName \"litmus\"\n#sessionInfo vendor \"litmus\"\n#sessionInfo renderer \"{}\"\n#sessionInfo commandLineParameters \"{}\"\n\n#beginSession\n",
            crate::pixels::fnv1a(version.as_bytes()) as u32,
            quoted(device),
            quoted(command_line)
        );
        q.write(head.as_bytes())?;
        Ok(q)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<()> {
        self.out
            .write_all(bytes)
            .map_err(|e| Error::runtime(format!("cannot write {}: {e}", self.path.display())))?;
        if self.flush {
            self.out.flush().map_err(|e| {
                Error::runtime(format!("cannot write {}: {e}", self.path.display()))
            })?;
        }
        Ok(())
    }

    fn case(&mut self, name: &str, xml: &[u8]) -> Result<()> {
        self.write(format!("\n#beginTestCaseResult {name}\n").as_bytes())?;
        self.write(xml)?;
        self.write(b"\n#endTestCaseResult\n")
    }

    fn end(mut self) -> Result<()> {
        self.write(b"\n#endSession\n")?;
        self.out
            .flush()
            .map_err(|e| Error::runtime(format!("cannot write {}: {e}", self.path.display())))
    }
}

/// One case's `<TestCaseResult>` document.
struct CaseXml {
    w: Writer<Vec<u8>>,
}

impl CaseXml {
    fn new(name: &str) -> Result<CaseXml> {
        let mut w = Writer::new_with_indent(Vec::new(), b' ', 1);
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
            .map_err(xml_error)?;
        let mut root = BytesStart::new("TestCaseResult");
        root.push_attribute(("Version", "0.3.4"));
        root.push_attribute(("CasePath", name));
        root.push_attribute(("CaseType", "SelfValidate"));
        w.write_event(Event::Start(root)).map_err(xml_error)?;
        Ok(CaseXml { w })
    }

    fn element(&mut self, tag: &str, attrs: &[(&str, &str)], text: &str) -> Result<()> {
        let mut e = BytesStart::new(tag);
        for a in attrs {
            e.push_attribute(*a);
        }
        self.w.write_event(Event::Start(e)).map_err(xml_error)?;
        self.w
            .write_event(Event::Text(BytesText::new(text)))
            .map_err(xml_error)?;
        self.w
            .write_event(Event::End(BytesEnd::new(tag)))
            .map_err(xml_error)
    }

    fn text(&mut self, t: &str) -> Result<()> {
        self.element("Text", &[], t)
    }

    fn number(&mut self, name: &str, description: &str, unit: &str, v: &str) -> Result<()> {
        self.element(
            "Number",
            &[
                ("Name", name),
                ("Description", description),
                ("Tag", "Result"),
                ("Unit", unit),
            ],
            v,
        )
    }

    fn open(&mut self, tag: &str, attrs: &[(&str, &str)]) -> Result<()> {
        let mut e = BytesStart::new(tag);
        for a in attrs {
            e.push_attribute(*a);
        }
        self.w.write_event(Event::Start(e)).map_err(xml_error)
    }

    fn close(&mut self, tag: &str) -> Result<()> {
        self.w
            .write_event(Event::End(BytesEnd::new(tag)))
            .map_err(xml_error)
    }

    fn finish(mut self, code: &str, detail: &str) -> Result<Vec<u8>> {
        self.element("Result", &[("StatusCode", code)], detail)?;
        self.close("TestCaseResult")?;
        Ok(self.w.into_inner())
    }
}

/// The figures of a compare's metric (`max_diff=3 identical=99.5% ...`) as QPA numbers.
fn numbers(x: &mut CaseXml, metric: &str) -> Result<()> {
    for field in metric.split_whitespace() {
        let Some((k, v)) = field.split_once('=') else {
            continue;
        };
        let (v, unit) = match v.strip_suffix('%') {
            Some(p) => (p, "%"),
            None => (v, ""),
        };
        if v.parse::<f64>().is_ok() && !k.is_empty() {
            x.number(k, k, unit, v)?;
        }
    }
    Ok(())
}

/// A failing case's images (as the conformance worker keeps them), as an ImageSet of base64
/// PNGs named as the CTS names them: Result, Reference, ErrorMask.
fn image_set(x: &mut CaseXml, dir: &Path) -> Result<()> {
    let images = [
        ("result.png", "Result", "The device's image"),
        ("reference.png", "Reference", "The reference image"),
        ("diff.png", "ErrorMask", "Where they differ"),
    ];
    if !dir.join("result.png").is_file() {
        return Ok(());
    }
    x.open(
        "ImageSet",
        &[
            ("Name", "Result"),
            ("Description", "Image comparison result"),
        ],
    )?;
    for (file, name, description) in images {
        let Ok(bytes) = std::fs::read(dir.join(file)) else {
            continue;
        };
        let (w, h) = match crate::pixels::decode_png(&bytes) {
            Ok(img) => (img.width.to_string(), img.height.to_string()),
            Err(_) => continue,
        };
        let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
        x.element(
            "Image",
            &[
                ("Name", name),
                ("Width", &w),
                ("Height", &h),
                ("Format", "RGBA8888"),
                ("CompressionMode", "PNG"),
                ("Description", description),
            ],
            &data,
        )?;
    }
    x.close("ImageSet")
}

/// dEQP's status name and its stdout detail for a litmus status.
fn deqp_status(s: Status) -> &'static str {
    match s {
        Status::Pass => "Pass",
        Status::Skip => "NotSupported",
        Status::Timeout => "Timeout",
        Status::Crash => "Crash",
        _ => "Fail",
    }
}

/// One line, no parenthesis to end it early: what dEQP's status line may carry.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// What deqp-runner's driver guard asks of a device: its name, the API and driver versions,
/// the device extensions (sorted).
pub struct DriverInfo {
    /// The device's name.
    pub renderer: String,
    /// The driver's name and version, as the device reports them.
    pub version: String,
    pub(crate) extensions: Vec<String>,
}

/// The renderer and version strings of the opened device.
pub fn driver_info(ctx: &crate::gpu::Context) -> DriverInfo {
    let r = &ctx.report;
    // SAFETY: the physical device was enumerated from this instance, which the Context keeps
    // alive.
    let exts = unsafe {
        ctx.instance
            .raw
            .enumerate_device_extension_properties(ctx.physical)
    }
    .unwrap_or_default();
    let mut extensions: Vec<String> = exts
        .iter()
        .filter_map(|e| e.extension_name_as_c_str().ok())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    extensions.sort();
    DriverInfo {
        renderer: r.name.clone(),
        version: format!("Vulkan {} {}", r.api_version, r.driver),
        extensions,
    }
}

/// The checks deqp-runner makes before a run (`--renderer-check`, `--version-check`,
/// `--extensions-check`), made by litmus on the device it opened (the caller prints the
/// renderer and version lines deqp-runner prints first).
pub fn check_driver(
    info: &DriverInfo,
    renderer: Option<&str>,
    version: Option<&str>,
    extensions: Option<&Path>,
) -> Result<()> {
    for (option, regex, text) in [
        ("--renderer-check", renderer, &info.renderer),
        ("--version-check", version, &info.version),
    ] {
        let Some(regex) = regex else { continue };
        let re = regex::Regex::new(regex).map_err(|e| {
            Error::input(format!("{option} {regex}: not a regular expression: {e}"))
        })?;
        if !re.is_match(text) {
            return Err(Error::runtime(format!(
                "{option} {regex}: the device says `{text}`, which does not match: this run is not for this driver"
            )));
        }
    }
    if let Some(file) = extensions {
        let text =
            crate::files::read_option_text("--extensions-check", file, crate::files::Kind::List)?;
        let want: std::collections::BTreeSet<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let have: std::collections::BTreeSet<&str> =
            info.extensions.iter().map(String::as_str).collect();
        let missing: Vec<&&str> = want.difference(&have).collect();
        let unexpected: Vec<&&str> = have.difference(&want).collect();
        if !missing.is_empty() || !unexpected.is_empty() {
            return Err(Error::runtime(format!(
                "--extensions-check {}: the device's extensions differ: missing {missing:?}, unexpected {unexpected:?}",
                file.display()
            )));
        }
    }
    Ok(())
}

/// The info cases' texts: the device, the driver and API versions, the device extensions.
fn info_texts(w: &Worker, what: &str) -> Vec<String> {
    let Some(ctx) = w.session().context() else {
        return Vec::new();
    };
    let info = driver_info(ctx);
    match what {
        "renderer" => vec![info.renderer],
        "version" => vec![info.version],
        _ => info.extensions,
    }
}

/// The run's totals, as dEQP prints them after `DONE!`.
#[derive(Default)]
struct Totals {
    pass: usize,
    fail: usize,
    not_supported: usize,
    all: usize,
}

impl Totals {
    fn add(&mut self, status: Status) {
        self.all += 1;
        match status {
            Status::Pass => self.pass += 1,
            Status::Skip => self.not_supported += 1,
            _ => self.fail += 1,
        }
    }

    fn print(&self, out: &mut impl Write) -> std::io::Result<()> {
        let pct = |n: usize| {
            if self.all == 0 {
                0.0
            } else {
                100.0 * n as f64 / self.all as f64
            }
        };
        writeln!(out, "\nDONE!\n\nTest run totals:")?;
        writeln!(
            out,
            "  Passed:        {}/{} ({:.1}%)",
            self.pass,
            self.all,
            pct(self.pass)
        )?;
        writeln!(
            out,
            "  Failed:        {}/{} ({:.1}%)",
            self.fail,
            self.all,
            pct(self.fail)
        )?;
        writeln!(
            out,
            "  Not supported: {}/{} ({:.1}%)",
            self.not_supported,
            self.all,
            pct(self.not_supported)
        )?;
        writeln!(out, "  Warnings:      0/{} (0.0%)", self.all)?;
        writeln!(out, "  Waived:        0/{} (0.0%)", self.all)
    }
}

/// The worker `litmus deqp` judges its cases with, keeping images in `scratch`, and its
/// scratch files in a folder of this process's inside it: deqp-runner's output folder, where a
/// crash or a kill leaves them with the run's other files rather than in the system's temp dir.
fn open_worker(o: &DeqpOptions, gpu: &GpuOptions, scratch: &std::path::Path) -> Result<Worker> {
    let own = scratch.join(format!(".litmus-deqp-{}", std::process::id()));
    let desc = WorkerDesc {
        out: scratch,
        images: if o.images {
            ImageMode::Failed
        } else {
            ImageMode::None
        },
        judge: o.judge,
        reference: o.reference.as_ref(),
        suites: &o.suites,
        blessing: false,
        scratch: Some(&own),
        diagnose_terms: false,
    };
    Worker::open(&desc, gpu)
}

/// Run case `name` (or answer an information case), writing what the QPA log keeps of it into
/// `x`: its status and its one-line figure.
fn run_one(
    worker: &mut Worker,
    x: &mut CaseXml,
    by_name: &std::collections::HashMap<&str, &Case>,
    name: &str,
    scratch: &std::path::Path,
) -> Result<(Status, String)> {
    Ok(if let Some(what) = info_case(name) {
        for t in info_texts(worker, what) {
            x.text(&t)?;
        }
        (Status::Pass, format!("{what} of {}", worker.device()))
    } else if let Some(case) = by_name.get(name) {
        // (The crash self-test aborts inside, as a crashing dEQP case takes dEQP down.)
        let (status, metric) = worker.run(case);
        x.open(
            "Section",
            &[
                ("Name", "Case"),
                ("Description", "The scene file and how it is judged"),
            ],
        )?;
        x.text(&format!("compare: {:?}", case.method))?;
        x.text(&case.text())?;
        x.close("Section")?;
        x.text(&metric)?;
        numbers(x, &metric)?;
        if status == Status::Fail {
            image_set(x, &super::worker::image_dir(scratch, name))?;
        }
        (status, metric)
    } else {
        (Status::Fail, format!("no case named {name} in this litmus"))
    })
}

/// Run `litmus deqp`.
pub fn run(o: &DeqpOptions, gpu: &GpuOptions) -> Result<()> {
    let all = super::selection::collect(&o.suites, o.builtin, false)?;
    let names = selected(o, &all)?;
    if o.runmode == RunMode::TxtCaselist {
        let path = write_caselist(&names)?;
        crate::progress::note(&format!("wrote {} ({} cases)", path.display(), names.len()));
        return Ok(());
    }
    let log = o
        .log
        .clone()
        .unwrap_or_else(|| PathBuf::from("TestResults.qpa"));
    // The worker keeps a failing case's images beside the log until they are in it (and the
    // flaky self-test its marker, so deqp-runner's rerun in a new process passes).
    let scratch = match log.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut worker = open_worker(o, gpu, &scratch)?;
    let mut qpa = Qpa::open(&log, o.flush, &worker.device(), &o.command_line)?;
    let by_name: std::collections::HashMap<&str, &Case> =
        all.iter().map(|c| (c.name.as_str(), c)).collect();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let say = |out: &mut std::io::StdoutLock, text: String| -> Result<()> {
        out.write_all(text.as_bytes())
            .and_then(|_| out.flush())
            .map_err(|e| Error::runtime(format!("writing stdout: {e}")))
    };
    say(
        &mut out,
        format!(
            "litmus {} (the dEQP protocol) on {}\n",
            env!("CARGO_PKG_VERSION"),
            worker.device()
        ),
    )?;
    let mut totals = Totals::default();
    for name in &names {
        say(&mut out, format!("\nTest case '{name}'..\n"))?;
        let start = Instant::now();
        let mut x = CaseXml::new(name)?;
        let (status, metric) = run_one(&mut worker, &mut x, &by_name, name, &scratch)?;
        if worker.session.abandoned() {
            // A frame that never finished (a user's function): the process ends in the case,
            // as a crash does, which deqp-runner reports as the case's.
            return Err(Error::runtime(
                metric.trim_start_matches("error: ").to_string(),
            ));
        }
        x.number(
            "TestDuration",
            "Test case duration in microseconds",
            "us",
            &start.elapsed().as_micros().to_string(),
        )?;
        let code = deqp_status(status);
        qpa.case(name, &x.finish(code, &one_line(&metric))?)?;
        let _ = std::fs::remove_dir_all(super::worker::image_dir(&scratch, name));
        totals.add(status);
        say(&mut out, format!("  {code} ({})\n", one_line(&metric)))?;
    }
    qpa.end()?;
    totals
        .print(&mut out)
        .map_err(|e| Error::runtime(format!("writing stdout: {e}")))?;
    drop(out);
    // The images folder goes if it is empty (it is litmus's, each case's images taken out).
    let _ = std::fs::remove_dir(scratch.join("images"));
    worker.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_as_deqp_does() {
        assert!(pattern_matches("litmus.*", "litmus.raster.fan.n_8"));
        assert!(pattern_matches("*.fan.*", "litmus.raster.fan.n_8"));
        assert!(pattern_matches(
            "litmus.raster.fan.n_8",
            "litmus.raster.fan.n_8"
        ));
        assert!(!pattern_matches(
            "litmus.raster.fan",
            "litmus.raster.fan.n_8"
        ));
        assert!(!pattern_matches("user.*", "litmus.raster.fan.n_8"));
        assert!(pattern_matches("*", "anything"));
    }

    #[test]
    fn info_cases_are_known_for_any_prefix() {
        assert_eq!(info_case("litmus.info.renderer"), Some("renderer"));
        assert_eq!(info_case("user.info.extensions"), Some("extensions"));
        assert_eq!(info_case("litmus.info.vendor"), None);
        assert_eq!(info_case("litmus.lighting.x"), None);
    }

    #[test]
    fn a_case_document_is_well_formed_xml_with_the_cts_elements() {
        let mut x = CaseXml::new("litmus.a.b").unwrap();
        x.text("max_diff=3 identical=99.5% <&>").unwrap();
        numbers(&mut x, "max_diff=3 identical=99.5% note").unwrap();
        let bytes = x.finish("Fail", "max_diff=3").unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"),
            "{text}"
        );
        assert!(text.contains("CasePath=\"litmus.a.b\""), "{text}");
        assert!(text.contains("&lt;&amp;&gt;"), "{text}");
        assert!(text.contains("<Number Name=\"identical\" Description=\"identical\" Tag=\"Result\" Unit=\"%\">99.5</Number>"), "{text}");
        assert!(
            text.contains("<Result StatusCode=\"Fail\">max_diff=3</Result>"),
            "{text}"
        );
        let mut reader = quick_xml::Reader::from_str(&text);
        loop {
            match reader.read_event() {
                Ok(Event::Eof) => break,
                Ok(_) => {}
                Err(e) => panic!("{e}: {text}"),
            }
        }
    }
}
