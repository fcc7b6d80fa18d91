//! AmberScript's text, the parts litmus writes: SPIR-V as hex, uniform blocks as annotated
//! 32-bit words, vertex floats that read back to the same bits, and the expectations of every
//! pixel as few commands as say them. Facts of amber's parser the writer keeps to
//! (src/tokenizer.cc, src/amberscript/parser.cc at fc02f9ba):
//! - a token is a float only with a `.` in it ("1e-7" is the integer 1, then a word);
//! - tokens end at a space, `\r`, `\n`, `(`, `)` or `,`, never at a tab;
//! - a shader's text runs to the first `END` anywhere, and SPIRV-HEX must end at its last byte
//!   (whitespace before `END` makes amber read the same byte forever).

use std::fmt::Write as _;

use super::expect::Expected;

/// SPIR-V words as SPIRV-HEX: each word's bytes, least significant first, 16 words a line,
/// `END` straight after the last byte.
pub fn spirv_hex(words: &[u32]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = Vec::with_capacity(words.len() * 12 + 8);
    for (i, w) in words.iter().enumerate() {
        for (k, b) in w.to_le_bytes().into_iter().enumerate() {
            if i > 0 || k > 0 {
                s.push(if i % 16 == 0 && k == 0 { b'\n' } else { b' ' });
            }
            s.extend([DIGITS[(b >> 4) as usize], DIGITS[(b & 15) as usize]]);
        }
    }
    s.extend(b"END\n");
    String::from_utf8(s).expect("ASCII")
}

/// `x` appended as a float amber reads back to the same 32 bits: the shortest form that does
/// through a double (amber parses a double, then narrows it), with a `.` so that it is taken
/// for a float.
pub fn push_float(s: &mut String, x: f32) {
    debug_assert!(x.is_finite(), "only finite floats are written");
    let start = s.len();
    let _ = write!(s, "{x:?}");
    if !s[start..].contains('.') {
        // "1e-7" -> "1.0e-7"
        match s[start..].find('e') {
            Some(at) => s.insert_str(start + at, ".0"),
            None => s.push_str(".0"),
        }
    }
    let back = s[start..].parse::<f64>().map(|d| d as f32).ok();
    if back.map(f32::to_bits) != Some(x.to_bits()) {
        // Nine significant digits always read back exactly.
        s.truncate(start);
        let _ = write!(s, "{x:.8e}");
    }
}

/// `push_float` as a string.
pub fn float(x: f32) -> String {
    let mut s = String::new();
    push_float(&mut s, x);
    s
}

/// A byte in decimal, appended.
fn push_u8(s: &mut String, b: u8) {
    if b >= 100 {
        s.push((b'0' + b / 100) as char);
    }
    if b >= 10 {
        s.push((b'0' + b / 10 % 10) as char);
    }
    s.push((b'0' + b % 10) as char);
}

/// What a group of words holds, for the comment beside them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ty {
    /// 32-bit floats.
    F32,
    /// 32-bit signed integers.
    I32,
}

/// A named run of words in a block.
#[derive(Clone, Debug)]
pub struct Field {
    /// The name the comment gives it (a uniform's member).
    pub name: String,
    /// Byte offset in the block.
    pub(crate) offset: usize,
    pub(crate) words: usize,
    pub(crate) ty: Ty,
}

impl Field {
    /// A field of `words` 32-bit words of type `ty`, `offset` bytes into its block.
    pub fn new(name: impl Into<String>, offset: usize, words: usize, ty: Ty) -> Field {
        Field {
            name: name.into(),
            offset,
            words,
            ty,
        }
    }
}

/// A uniform or push-constant block's bytes as `uint32` DATA: each field on its lines, hex
/// words (0 for zero), its values in a comment. A field of zeros only is one line, said so.
pub fn words_block(bytes: &[u8], fields: &[Field]) -> String {
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect();
    let mut s = String::new();
    let zero = |f: &Field| {
        words[f.offset / 4..f.offset / 4 + f.words]
            .iter()
            .all(|&v| v == 0)
    };
    // The group a field belongs to: `lights[3]` for `lights[3].position`.
    let group = |f: &Field| f.name.split_once('.').map(|(g, _)| g.to_string());
    let mut i = 0;
    while i < fields.len() {
        let f = &fields[i];
        let w = &words[f.offset / 4..f.offset / 4 + f.words];
        let hex = |v: &u32| {
            if *v == 0 {
                "0".to_string()
            } else {
                format!("0x{v:08x}")
            }
        };
        if zero(f) {
            // A group all zero (an unused light) is one line.
            let mut end = i + 1;
            if let Some(g) = group(f) {
                while end < fields.len()
                    && zero(&fields[end])
                    && group(&fields[end]).as_ref() == Some(&g)
                {
                    end += 1;
                }
            }
            let whole = end - i > 1
                && (end == fields.len() || group(&fields[end]) != group(f))
                && (i == 0 || group(&fields[i - 1]) != group(f));
            let (count, name) = if whole {
                let n: usize = fields[i..end].iter().map(|f| f.words).sum();
                (n, format!("{}: 0 (unused)", group(f).expect("a group")))
            } else {
                end = i + 1;
                (f.words, format!("{}: 0", f.name))
            };
            let _ = writeln!(s, "{}  # {name}", vec!["0"; count].join(" "));
            i = end;
            continue;
        }
        i += 1;
        let shown: Vec<String> = w
            .iter()
            .map(|&v| match f.ty {
                Ty::F32 => trimmed(f32::from_bits(v)),
                Ty::I32 => (v as i32).to_string(),
            })
            .collect();
        for (k, line) in w.chunks(4).enumerate() {
            let line: Vec<String> = line.iter().map(hex).collect();
            let comment = match (k, f.words) {
                (0, 1) => format!("  # {} = {}", f.name, shown[0]),
                (0, _) if f.words <= 4 => format!("  # {} = ({})", f.name, shown.join(", ")),
                _ => format!(
                    "  # {}[{}] = ({})",
                    f.name,
                    k,
                    shown[4 * k..(4 * k + 4).min(shown.len())].join(", ")
                ),
            };
            let _ = writeln!(s, "{}{comment}", line.join(" "));
        }
    }
    s
}

/// A value for people: at most 6 significant digits.
fn trimmed(x: f32) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// How the framebuffer's bytes are laid out: litmus's R8G8B8A8, or B8G8R8A8 (what amber's
/// `-i` writes as a PNG).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// R8G8B8A8: litmus's own images.
    Rgba,
    /// B8G8R8A8: what amber writes a PNG from.
    Bgra,
}

impl Layout {
    /// The layout's UNORM format's name in Amber's script language.
    pub fn unorm(self) -> &'static str {
        match self {
            Layout::Rgba => "R8G8B8A8_UNORM",
            Layout::Bgra => "B8G8R8A8_UNORM",
        }
    }

    /// The layout's UINT format's name in Amber's script language (exact byte comparisons).
    pub fn uint(self) -> &'static str {
        match self {
            Layout::Rgba => "R8G8B8A8_UINT",
            Layout::Bgra => "B8G8R8A8_UINT",
        }
    }

    /// A pixel's RGBA channels in memory order.
    fn order(self, p: [u8; 4]) -> [u8; 4] {
        match self {
            Layout::Rgba => p,
            Layout::Bgra => [p[2], p[1], p[0], p[3]],
        }
    }
}

/// Runs of one color this long or longer become a rectangle probe.
const MIN_RECT: u32 = 4;

/// The expectation of every pixel, as commands: rectangles of one exact color as EQ_RGBA
/// probes of `framebuffer` (merged down the rows), every other pixel that is not open as byte
/// ranges of `bytes` (the framebuffer copied into an 8-bit integer buffer): one EQ line for a
/// run of exact pixels, a GE and an LE line otherwise. Open pixels are not checked. A failure
/// names the line; its index counts the line's values (pixel = index / 4 from the run's x).
pub fn every_pixel(e: &Expected, framebuffer: &str, bytes: &str, layout: Layout) -> String {
    let h = e.image.height;
    let mut s = String::new();
    // Rectangles open from an earlier row: (x0, x1, color, y0, rows).
    let mut open_rects: Vec<(u32, u32, [u8; 4], u32, u32)> = Vec::new();
    let flush = |s: &mut String, r: &(u32, u32, [u8; 4], u32, u32)| {
        let (x0, x1, c, y0, rows) = *r;
        let _ = writeln!(
            s,
            "EXPECT {framebuffer} IDX {x0} {y0} SIZE {} {rows} EQ_RGBA {} {} {} {}",
            x1 - x0,
            c[0],
            c[1],
            c[2],
            c[3]
        );
    };
    let mut spans = String::new();
    for y in 0..h {
        let (mut rects, runs) = row_runs(e, y);
        // Rectangles continue down when the row has the same one.
        let mut next = Vec::new();
        for r in open_rects.drain(..) {
            match rects
                .iter()
                .position(|&(a, b, c)| (a, b, c) == (r.0, r.1, r.2))
            {
                Some(k) => {
                    rects.remove(k);
                    next.push((r.0, r.1, r.2, r.3, r.4 + 1));
                }
                None => flush(&mut s, &r),
            }
        }
        next.extend(rects.into_iter().map(|(a, b, c)| (a, b, c, y, 1)));
        open_rects = next;
        for (x0, x1) in runs {
            byte_lines(&mut spans, e, bytes, layout, y, x0..x1);
        }
    }
    for r in &open_rects {
        flush(&mut s, r);
    }
    s.push_str(&spans);
    s
}

/// Row `y` of the expectation cut into runs of one exact color at least MIN_RECT long (x0, x1,
/// color), and the runs between them of pixels checked byte by byte (x0, x1); open pixels in
/// neither.
#[allow(clippy::type_complexity)]
fn row_runs(e: &Expected, y: u32) -> (Vec<(u32, u32, [u8; 4])>, Vec<(u32, u32)>) {
    let w = e.image.width;
    let at = |x: u32| e.range((y * w + x) as usize);
    let exact = |x: u32| {
        let (lo, hi) = at(x);
        (lo == hi).then_some(lo)
    };
    let free = |x: u32| at(x) == ([0; 4], [255; 4]);
    // The run of one exact color starting at x, if long enough for a rectangle.
    let rect = |x: u32| {
        let c = exact(x)?;
        let end = (x + 1..w).find(|&e| exact(e) != Some(c)).unwrap_or(w);
        (end - x >= MIN_RECT).then_some((end, c))
    };
    let (mut rects, mut runs) = (Vec::new(), Vec::new());
    let mut x = 0;
    while x < w {
        if let Some((end, c)) = rect(x) {
            rects.push((x, end, c));
            x = end;
        } else if free(x) {
            x += 1;
        } else {
            // Checked pixels up to the next rectangle or open pixel.
            let start = x;
            x += 1;
            while x < w && !free(x) && rect(x).is_none() {
                x += 1;
            }
            runs.push((start, x));
        }
    }
    (rects, runs)
}

/// The byte lines of the pixels `xs` of row `y`: one EQ line where each is exact, else a GE and
/// an LE line, the values in the framebuffer's byte order.
fn byte_lines(
    out: &mut String,
    e: &Expected,
    bytes: &str,
    layout: Layout,
    y: u32,
    xs: std::ops::Range<u32>,
) {
    let w = e.image.width;
    let at = |x: u32| e.range((y * w + x) as usize);
    let values = |low: bool| -> String {
        let mut v = String::with_capacity(16 * xs.len());
        for x in xs.clone() {
            let (lo, hi) = at(x);
            for b in layout.order(if low { lo } else { hi }) {
                if !v.is_empty() {
                    v.push(' ');
                }
                push_u8(&mut v, b);
            }
        }
        v
    };
    let offset = 4 * (y * w + xs.start);
    let _ = writeln!(out, "# row {y}, x {}..{}", xs.start, xs.end - 1);
    if xs.clone().all(|x| at(x).0 == at(x).1) {
        let _ = writeln!(out, "EXPECT {bytes} IDX {offset} EQ {}", values(true));
    } else {
        let _ = writeln!(out, "EXPECT {bytes} IDX {offset} GE {}", values(true));
        let _ = writeln!(out, "EXPECT {bytes} IDX {offset} LE {}", values(false));
    }
}

/// A probe's TOLERANCE for `levels` either way: amber compares UNORM channels in [0, 1], so
/// half a level more than the levels allowed (exact: half a level).
pub fn tolerance(levels: [u8; 4]) -> String {
    let t: Vec<String> = levels
        .iter()
        .map(|&l| format!("{:.6}", (l as f64 + 0.5) / 255.0))
        .collect();
    t.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Method;
    use crate::pixels::Rgba8;

    #[test]
    fn hex_is_little_endian_and_ends_at_the_last_byte() {
        let s = spirv_hex(&[0x0723_0203, 0x0001_0500]);
        assert_eq!(s, "03 02 23 07 00 05 01 00END\n");
        let many = spirv_hex(&[0; 17]);
        assert_eq!(many.lines().count(), 2);
    }

    #[test]
    fn bytes_are_decimal() {
        for b in [0u8, 7, 10, 99, 100, 255] {
            let mut s = String::new();
            push_u8(&mut s, b);
            assert_eq!(s, b.to_string());
        }
    }

    #[test]
    fn floats_read_back_to_their_bits_and_always_have_a_point() {
        for x in [
            0.1f32,
            -0.0,
            1.0,
            1e-7,
            3.4e38,
            f32::MIN_POSITIVE,
            1e-45,
            0.3,
            2.0 / 3.0,
        ] {
            let s = float(x);
            assert!(s.contains('.'), "{s}");
            let back = s.parse::<f64>().unwrap() as f32;
            assert_eq!(back.to_bits(), x.to_bits(), "{x} -> {s}");
        }
        assert_eq!(float(-0.0), "-0.0");
        assert_eq!(float(1e-7), "1.0e-7");
    }

    #[test]
    fn words_carry_their_values_in_comments() {
        let bytes: Vec<u8> = [1.0f32, 0.5]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .chain(7i32.to_le_bytes())
            .chain([0u8; 8])
            .collect();
        let fields = [
            Field::new("v", 0, 2, Ty::F32),
            Field::new("n", 8, 1, Ty::I32),
            Field::new("pad", 12, 2, Ty::I32),
        ];
        assert_eq!(
            words_block(&bytes, &fields),
            "0x3f800000 0x3f000000  # v = (1, 0.5)\n0x00000007  # n = 7\n0 0  # pad: 0\n"
        );
        // A group all zero is one line.
        let fields = [
            Field::new("l[0].a", 0, 2, Ty::F32),
            Field::new("l[1].a", 8, 2, Ty::F32),
            Field::new("l[1].b", 16, 2, Ty::I32),
        ];
        let bytes: Vec<u8> = 1.0f32.to_le_bytes().into_iter().chain([0u8; 20]).collect();
        assert_eq!(
            words_block(&bytes, &fields),
            "0x3f800000 0  # l[0].a = (1, 0)\n0 0 0 0  # l[1]: 0 (unused)\n"
        );
    }

    #[test]
    fn every_pixel_merges_rectangles_and_lists_the_rest() {
        // 6x2: a background row, then four background pixels and two shaded ones.
        let mut img = Rgba8::new(6, 2);
        for x in 0..6 {
            img.put(x, 0, [1, 2, 3, 254]);
            img.put(x, 1, [1, 2, 3, 254]);
        }
        img.put(4, 1, [100, 50, 25, 255]);
        img.put(5, 1, [101, 50, 25, 255]);
        let e = super::super::expect::from_model(&img, 254, Method::Threshold(1));
        let s = every_pixel(&e, "fb", "bytes", Layout::Rgba);
        // The shaded pixels within 1 level: a range.
        assert!(
            s.contains("EXPECT bytes IDX 40 GE 99 49 24 255 100 49 24 255\n"),
            "{s}"
        );
        assert!(
            s.contains("EXPECT bytes IDX 40 LE 101 51 26 255 102 51 26 255\n"),
            "{s}"
        );
        let exact = super::super::expect::from_model(&img, 254, Method::Exact);
        let s = every_pixel(&exact, "fb", "bytes", Layout::Rgba);
        assert_eq!(
            s,
            "EXPECT fb IDX 0 0 SIZE 6 1 EQ_RGBA 1 2 3 254\n\
             EXPECT fb IDX 0 1 SIZE 4 1 EQ_RGBA 1 2 3 254\n\
             # row 1, x 4..5\n\
             EXPECT bytes IDX 40 EQ 100 50 25 255 101 50 25 255\n"
        );
        let bgra = every_pixel(&exact, "fb", "bytes", Layout::Bgra);
        assert!(bgra.contains("EQ 25 50 100 255 25 50 101 255"), "{bgra}");
    }
}
