//! `litmus compare`: two PNG files, compared.

use std::path::PathBuf;

use clap::Args;

use super::check_output_path;
use litmus::error::{Error, Result};
use litmus::metrics::{self, Coverage, Metrics};
use litmus::pixels::Rgba8;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The reference image (PNG).
    a: PathBuf,
    /// The image to compare with it (PNG, same size).
    b: PathBuf,
    /// Write a difference heatmap: magnitude as color (blue 1, cyan 2, green 3-4, yellow 5-16,
    /// red more), coverage mismatches magenta, identical pixels as the reference dimmed.
    #[arg(long, value_name = "HEAT.png")]
    diff: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// The background color, to tell covered pixels from background: R,G,B[,A] in 0..=255.
    /// Default: the most frequent color on the border of A.
    #[arg(long, value_parser = parse_rgba8, value_name = "R,G,B[,A]")]
    background: Option<[u8; 4]>,
    /// Exit 1 unless coverage is identical and every channel is within this many levels.
    #[arg(long, value_name = "N")]
    tolerance: Option<u8>,
}

fn parse_rgba8(s: &str) -> std::result::Result<[u8; 4], String> {
    let parts: std::result::Result<Vec<u8>, _> =
        s.split(',').map(|p| p.trim().parse::<u8>()).collect();
    match parts {
        Ok(v) if v.len() == 3 => Ok([v[0], v[1], v[2], 255]),
        Ok(v) if v.len() == 4 => Ok([v[0], v[1], v[2], v[3]]),
        _ => Err(format!(
            "expected R,G,B or R,G,B,A with each in 0..=255, found `{s}`"
        )),
    }
}

pub(super) fn print(m: &Metrics, json: bool, extra: serde_json::Value) {
    if json {
        let mut v = serde_json::to_value(m).expect("metrics serialize");
        if let (Some(obj), serde_json::Value::Object(e)) = (v.as_object_mut(), extra) {
            obj.extend(e);
        }
        // PSNR of identical images is infinite; JSON has no infinity.
        if m.psnr_db.is_infinite() {
            v["psnr_db"] = serde_json::Value::Null;
        }
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        println!("{}", m.report());
    }
}

pub fn run_compare(args: &CompareArgs) -> Result<()> {
    if let Some(d) = &args.diff {
        check_output_path("--diff", d)?;
    }
    let a = Rgba8::read_png(&args.a)?;
    let b = Rgba8::read_png(&args.b)?;
    let bg = args
        .background
        .unwrap_or_else(|| metrics::guess_background(&a));
    let coverage = Coverage::Background(bg);
    let m = metrics::compare(&a, &b, &coverage)?;
    if let Some(d) = &args.diff {
        metrics::heatmap(&a, &b, &coverage)?.write_png(d)?;
    }
    let agrees = args.tolerance.map(|t| m.agrees(t));
    print(
        &m,
        args.json,
        serde_json::json!({ "background": bg, "agrees": agrees }),
    );
    match (agrees, args.tolerance) {
        (Some(false), Some(t)) => Err(Error::runtime(format!(
            "the images disagree (tolerance {t} levels, identical coverage)"
        ))),
        _ => Ok(()),
    }
}
