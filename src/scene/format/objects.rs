//! The scene file's `[[object]]` tables: the mesh (a file, or a procedural shape checked
//! against the memory budget) and the transform.

use super::*;

impl Cx<'_> {
    pub(super) fn object(&self, o: &Spanned<FileObject>, key: &str) -> Result<Object> {
        let f = o.get_ref();
        let Some(mesh) = &f.mesh else {
            return Err(self.err(o.span(), &format!("{key}.mesh"), "every object needs a mesh: a path to an OBJ file or { sphere = {} }, { plane = {} }, { cube = {} }, { torus = {} }"));
        };
        let mut object = Object::new(self.mesh(mesh, &format!("{key}.mesh"))?);
        object.material = f.material.as_ref().map(|m| m.get_ref().clone());
        object.translate = self.vec3(&f.translate, &format!("{key}.translate"), Vec3::ZERO)?;
        object.rotate = self.vec3(&f.rotate, &format!("{key}.rotate"), Vec3::ZERO)?;
        if let Some(s) = &f.scale {
            let k = format!("{key}.scale");
            let scale = match s.get_ref() {
                toml::Value::Integer(i) => Vec3::splat(*i as f32),
                toml::Value::Float(x) => Vec3::splat(*x as f32),
                toml::Value::Array(a) => {
                    let nums: Option<Vec<f64>> = a.iter().map(as_f64).collect();
                    let nums = nums.ok_or_else(|| {
                        self.err(s.span(), &k, "expected a number or [sx, sy, sz]")
                    })?;
                    self.vec3_of(&nums, s.span(), &k)?
                }
                other => {
                    return Err(self.err(
                        s.span(),
                        &k,
                        format!(
                            "expected a number or [sx, sy, sz], found {}",
                            other.type_str()
                        ),
                    ));
                }
            };
            if !scale.is_finite()
                || scale.cmpeq(Vec3::ZERO).any()
                || scale.abs().max_element() > 1e30
            {
                return Err(self.err(
                    s.span(),
                    &k,
                    format!("expected finite, non-zero factors, found {scale}"),
                ));
            }
            object.scale = scale;
        }
        Ok(object)
    }

    /// A procedural mesh `shape` from its (already name-checked) parameters.
    fn procedural(
        &self,
        shape: &str,
        params: &toml::Table,
        span: Range<usize>,
        key: &str,
    ) -> Result<MeshSource> {
        let int = |name: &str, default: u32, lo: u32, hi: u32| -> Result<u32> {
            match params.get(name) {
                None => Ok(default),
                Some(toml::Value::Integer(i)) if (lo as i64..=hi as i64).contains(i) => {
                    Ok(*i as u32)
                }
                Some(other) => Err(self.err(
                    span.clone(),
                    &format!("{key}.{shape}.{name}"),
                    format!("expected an integer in {lo}..={hi}, found {other}"),
                )),
            }
        };
        Ok(match shape {
            "sphere" => MeshSource::Sphere {
                stacks: int("stacks", 16, 2, 1 << 16)?,
                slices: int("slices", 32, 3, 1 << 16)?,
            },
            "plane" => MeshSource::Plane {
                divisions: int("divisions", 8, 1, 1 << 12)?,
            },
            "cube" => MeshSource::Cube,
            _ => {
                let minor_radius = match params.get("minor_radius") {
                    None => 0.3,
                    Some(x) => match as_f64(x) {
                        Some(r) if r > 0.0 && r < 1.0 => r as f32,
                        _ => {
                            return Err(self.err(
                                span,
                                &format!("{key}.torus.minor_radius"),
                                format!("expected a number with 0 < minor_radius < 1, found {x}"),
                            ));
                        }
                    },
                };
                MeshSource::Torus {
                    rings: int("rings", 32, 3, 1 << 16)?,
                    sides: int("sides", 16, 3, 1 << 16)?,
                    minor_radius,
                }
            }
        })
    }

    fn mesh(&self, v: &Spanned<toml::Value>, key: &str) -> Result<MeshSource> {
        let span = v.span();
        const SHAPES: &str = "a path to an OBJ file, or one of { sphere = { stacks, slices } }, { plane = { divisions } }, { cube = {} }, { torus = { rings, sides, minor_radius } }";
        let table = match v.get_ref() {
            toml::Value::String(path) if !path.is_empty() => {
                return Ok(MeshSource::Obj(PathBuf::from(path)));
            }
            toml::Value::Table(t) if t.len() == 1 => t,
            _ => return Err(self.err(span, key, format!("expected {SHAPES}"))),
        };
        let (shape, params) = table.iter().next().expect("one entry");
        let toml::Value::Table(params) = params else {
            return Err(self.err(
                span,
                &format!("{key}.{shape}"),
                "expected a table of parameters, e.g. {}",
            ));
        };
        let allowed: &[&str] = match shape.as_str() {
            "sphere" => &["stacks", "slices"],
            "plane" => &["divisions"],
            "cube" => &[],
            "torus" => &["rings", "sides", "minor_radius"],
            other => {
                return Err(self.err(
                    span,
                    key,
                    format!("unknown mesh shape `{other}`: expected {SHAPES}"),
                ));
            }
        };
        if let Some(k) = params.keys().find(|k| !allowed.contains(&k.as_str())) {
            let expected = if allowed.is_empty() {
                "no parameters".to_string()
            } else {
                allowed.join(", ")
            };
            return Err(self.err(
                span,
                &format!("{key}.{shape}.{k}"),
                format!("unknown parameter: `{shape}` takes {expected}"),
            ));
        }
        let source = self.procedural(shape, params, span.clone(), key)?;
        let tris = source.procedural_triangles().unwrap_or(0);
        if tris > MAX_TRIANGLES {
            return Err(self.err(
                span,
                key,
                format!("{shape} would have {tris} triangles; at most {MAX_TRIANGLES} are allowed"),
            ));
        }
        Ok(source)
    }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}
