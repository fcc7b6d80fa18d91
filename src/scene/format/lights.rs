//! The scene file's `[[light]]` tables: the kind, which keys apply to it, and the attenuation.

use super::*;

impl Cx<'_> {
    pub(super) fn light(&self, f: &FileLight, key: &str) -> Result<Light> {
        let d = Light::default();
        let kind = self.light_kind(f, key, d.kind)?;
        self.keys_apply_to(f, key, kind)?;
        let direction = self.vec3(&f.direction, &format!("{key}.direction"), d.direction)?;
        let Some(direction) = direction.try_normalize() else {
            return Err(self.err(
                f.direction.as_ref().map_or(0..0, |v| v.span()),
                &format!("{key}.direction"),
                "must not be the zero vector",
            ));
        };
        Ok(Light {
            kind,
            direction,
            position: self.vec3(&f.position, &format!("{key}.position"), d.position)?,
            ambient: self.color(&f.ambient, &format!("{key}.ambient"), d.ambient)?,
            diffuse: self.color(&f.diffuse, &format!("{key}.diffuse"), d.diffuse)?,
            specular: self.color(&f.specular, &format!("{key}.specular"), d.specular)?,
            attenuation: self.attenuation(&f.attenuation, key, d.attenuation)?,
            cutoff: self.ranged(
                &f.cutoff,
                &format!("{key}.cutoff"),
                d.cutoff,
                limits::CUTOFF,
            )?,
            exponent: self.ranged(
                &f.exponent,
                &format!("{key}.exponent"),
                d.exponent,
                limits::EXPONENT,
            )?,
        })
    }

    fn light_kind(&self, f: &FileLight, key: &str, default: LightKind) -> Result<LightKind> {
        let Some(s) = &f.kind else {
            return Ok(default);
        };
        match s.get_ref().as_str() {
            "directional" => Ok(LightKind::Directional),
            "point" => Ok(LightKind::Point),
            "spot" => Ok(LightKind::Spot),
            other => Err(self.err(
                s.span(),
                &format!("{key}.type"),
                format!("expected one of directional, point, spot, found \"{other}\""),
            )),
        }
    }

    /// A key that does not apply to this type of light is a mistake worth reporting.
    fn keys_apply_to(&self, f: &FileLight, key: &str, kind: LightKind) -> Result<()> {
        use LightKind::*;
        // (key, where it is in the file if given, the types it applies to, how to say so)
        type Applies<'a> = (&'a str, Option<Range<usize>>, &'a [LightKind], &'a str);
        let keys: [Applies; 5] = [
            (
                "direction",
                f.direction.as_ref().map(|v| v.span()),
                &[Directional, Spot],
                "directional and spot lights",
            ),
            (
                "position",
                f.position.as_ref().map(|v| v.span()),
                &[Point, Spot],
                "point and spot lights",
            ),
            (
                "attenuation",
                f.attenuation.as_ref().map(|v| v.span()),
                &[Point, Spot],
                "point and spot lights",
            ),
            (
                "cutoff",
                f.cutoff.as_ref().map(|v| v.span()),
                &[Spot],
                "spot lights",
            ),
            (
                "exponent",
                f.exponent.as_ref().map(|v| v.span()),
                &[Spot],
                "spot lights",
            ),
        ];
        for (name, span, kinds, what) in keys {
            if let Some(span) = span {
                if !kinds.contains(&kind) {
                    return Err(self.err(
                        span,
                        &format!("{key}.{name}"),
                        format!("applies to {what} only, this is a {} light", kind.name()),
                    ));
                }
            }
        }
        Ok(())
    }

    fn attenuation(&self, v: &S<Vec<f64>>, key: &str, default: [f32; 3]) -> Result<[f32; 3]> {
        let Some(v) = v else { return Ok(default) };
        let a = v.get_ref();
        let ok = a.len() == 3
            && a.iter().all(|x| limits::ATTENUATION.contains(*x))
            && a.iter().any(|x| *x > 0.0);
        if !ok {
            return Err(self.err(
                v.span(),
                &format!("{key}.attenuation"),
                format!(
                    "expected [constant, linear, quadratic], each >= 0 and not all 0, found {a:?}"
                ),
            ));
        }
        Ok([a[0] as f32, a[1] as f32, a[2] as f32])
    }
}
