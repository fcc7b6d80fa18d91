//! A line-by-line check of an OBJ file before tobj reads it, so a broken file is reported with
//! the line that breaks it (tobj's own errors do not say where).

use crate::error::{Error, Result};

/// Check the statements litmus uses (v, vn, vt, f); others are left to tobj, which ignores them.
pub(crate) fn check(text: &str, file: &str) -> Result<()> {
    // Elements defined so far: v, vt, vn (faces may only refer back to these).
    let mut defined = [0i64; 3];
    let mut faces = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let err = |msg: String| Error::input(format!("{file}:{}: {msg}", i + 1));
        let mut words = line.split_whitespace();
        let Some(kw) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        match kw {
            "v" | "vn" => {
                numbers(kw, &rest, 3, "x y z").map_err(err)?;
                defined[if kw == "v" { 0 } else { 2 }] += 1;
            }
            "vt" => {
                numbers(kw, &rest, 1, "u [v [w]]").map_err(err)?;
                defined[1] += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(err(format!(
                        "a face needs at least 3 vertices, found {}",
                        rest.len()
                    )));
                }
                for corner in &rest {
                    face_corner(corner, defined).map_err(err)?;
                }
                faces += 1;
            }
            _ => {}
        }
    }
    if faces == 0 {
        return Err(Error::input(format!(
            "{file}: the OBJ file has no faces (`f` lines)"
        )));
    }
    Ok(())
}

/// The first `need` words after keyword `kw` are finite numbers (`what` names them).
fn numbers(kw: &str, rest: &[&str], need: usize, what: &str) -> std::result::Result<(), String> {
    if rest.len() < need {
        return Err(format!(
            "`{kw}` needs {need} numbers ({what}), found {}",
            rest.len()
        ));
    }
    for w in &rest[..need] {
        match w.parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() < 1e30 => {}
            _ => return Err(format!("`{kw}`: expected a finite number, found `{w}`")),
        }
    }
    Ok(())
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, each index referring to an element
/// already defined (`defined`: v, vt, vn counts).
fn face_corner(corner: &str, defined: [i64; 3]) -> std::result::Result<(), String> {
    let parts: Vec<&str> = corner.split('/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(format!(
            "malformed face vertex `{corner}`: expected v, v/vt, v//vn or v/vt/vn"
        ));
    }
    for (k, what) in ["vertex", "texture coordinate", "normal"]
        .into_iter()
        .enumerate()
    {
        let p = parts.get(k).copied().unwrap_or("");
        if p.is_empty() && k > 0 {
            continue;
        }
        let idx: i64 = p
            .parse()
            .map_err(|_| format!("malformed face vertex `{corner}`: `{p}` is not an index"))?;
        let count = defined[k];
        // OBJ indices start at 1; negative ones count back from the last defined.
        let ok = if idx > 0 {
            idx <= count
        } else {
            idx < 0 && -idx <= count
        };
        if !ok {
            return Err(if idx == 0 {
                format!("face {what} index 0: OBJ indices start at 1")
            } else {
                format!("face {what} index {idx} out of range: {count} defined so far")
            });
        }
    }
    Ok(())
}

/// Check an MTL file's color and number statements (tobj panics on some malformed ones).
pub(crate) fn check_mtl(text: &str, file: &str) -> Result<()> {
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let Some(kw) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let need = match kw {
            "Ka" | "Kd" | "Ks" | "Ke" | "Kt" | "Tf" => 3,
            "Ns" | "Ni" | "d" | "Tr" | "illum" => 1,
            _ => continue,
        };
        let err = |msg: String| Error::input(format!("{file}:{}: {msg}", i + 1));
        if rest.len() < need {
            return Err(err(format!(
                "`{kw}` needs {need} number{}, found {}",
                if need > 1 { "s" } else { "" },
                rest.len()
            )));
        }
        for w in &rest[..need] {
            match w.parse::<f64>() {
                Ok(x) if x.is_finite() => {}
                _ => {
                    return Err(err(format!(
                        "`{kw}`: expected a finite number, found `{w}`"
                    )));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        check(text, "m.obj").unwrap_err().to_string()
    }

    #[test]
    fn broken_mtl_files_name_the_line() {
        check_mtl("newmtl a\nKd 0.5 0.5 0.5\nNs 10\n", "m.mtl").unwrap();
        assert_eq!(
            check_mtl("newmtl a\nKd\n", "m.mtl")
                .unwrap_err()
                .to_string(),
            "m.mtl:2: `Kd` needs 3 numbers, found 0"
        );
        assert_eq!(
            check_mtl("Ns x\n", "m.mtl").unwrap_err().to_string(),
            "m.mtl:1: `Ns`: expected a finite number, found `x`"
        );
    }

    #[test]
    fn broken_files_name_the_line() {
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        check(&format!("{v}f 1 2 3\n"), "m.obj").unwrap();
        check(&format!("{v}vn 0 0 1\nf -3//1 -2//1 -1//1\n"), "m.obj").unwrap();
        assert_eq!(
            err(&format!("{v}f 1 2 4\n")),
            "m.obj:4: face vertex index 4 out of range: 3 defined so far"
        );
        assert_eq!(
            err(&format!("{v}f 0 1 2\n")),
            "m.obj:4: face vertex index 0: OBJ indices start at 1"
        );
        assert_eq!(
            err(&format!("{v}f 1 2\n")),
            "m.obj:4: a face needs at least 3 vertices, found 2"
        );
        assert_eq!(
            err(&format!("{v}f 1 x 3\n")),
            "m.obj:4: malformed face vertex `x`: `x` is not an index"
        );
        assert_eq!(
            err(&format!("{v}f 1//2 2 3\n")),
            "m.obj:4: face normal index 2 out of range: 0 defined so far"
        );
        assert_eq!(
            err("v 0 nan 0\n"),
            "m.obj:1: `v`: expected a finite number, found `nan`"
        );
        assert_eq!(
            err("v 0 0\n"),
            "m.obj:1: `v` needs 3 numbers (x y z), found 2"
        );
        assert_eq!(err(v), "m.obj: the OBJ file has no faces (`f` lines)");
        assert_eq!(
            err(&format!("{v}f 1/2/3/4 2 3\n")),
            "m.obj:4: malformed face vertex `1/2/3/4`: expected v, v/vt, v//vn or v/vt/vn"
        );
    }
}
