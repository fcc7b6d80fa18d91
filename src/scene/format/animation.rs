//! The scene file's `[animation]` table: frames, rate, orbits and sweeps.

use super::*;

impl Cx<'_> {
    pub(super) fn animation(&self, a: &FileAnimation, scene: &Scene) -> Result<Animation> {
        let mut anim = Animation::default();
        if a.frames.is_some() {
            anim.frames = Some(self.int(&a.frames, "animation.frames", 1, 1, MAX_FRAMES)?);
        }
        if a.fps.is_some() {
            anim.fps = Some(self.ranged(&a.fps, "animation.fps", 30.0, limits::FPS)?);
        }
        if a.camera_orbit.is_some() || a.camera_orbit_axis.is_some() {
            anim.camera_orbit = Some(Orbit {
                axis: self.axis(&a.camera_orbit_axis, "animation.camera_orbit_axis")?,
                degrees: self.ranged(
                    &a.camera_orbit,
                    "animation.camera_orbit",
                    360.0,
                    limits::ORBIT_DEGREES,
                )?,
            });
        }
        for (i, o) in a.light_orbit.iter().flatten().enumerate() {
            anim.light_orbits.push(self.light_orbit(i, o, scene)?);
        }
        for (i, sw) in a.sweep.iter().flatten().enumerate() {
            anim.sweeps.push(self.sweep(i, sw, scene)?);
        }
        Ok(anim)
    }

    /// A rotation axis (default +Y), normalized; zero is an error.
    fn axis(&self, v: &S<Vec<f64>>, key: &str) -> Result<Vec3> {
        let axis = self.vec3(v, key, Vec3::Y)?;
        axis.try_normalize().ok_or_else(|| {
            self.err(
                v.as_ref().map_or(0..0, |v| v.span()),
                key,
                "must not be the zero vector",
            )
        })
    }

    /// `[[animation.light_orbit]]` number i: an existing light, degrees, axis.
    fn light_orbit(
        &self,
        i: usize,
        o: &Spanned<FileLightOrbit>,
        scene: &Scene,
    ) -> Result<(usize, Orbit)> {
        let key = format!("animation.light_orbit[{i}]");
        let f = o.get_ref();
        let Some(light) = &f.light else {
            return Err(self.err(
                o.span(),
                &format!("{key}.light"),
                "give the index of the light to orbit (from 0)",
            ));
        };
        let n = scene.lights.len() as i64;
        if !(0..n).contains(light.get_ref()) {
            return Err(self.err(
                light.span(),
                &format!("{key}.light"),
                format!(
                    "expected a light index in 0..{n}, found {}",
                    light.get_ref()
                ),
            ));
        }
        let degrees = self.ranged(
            &f.degrees,
            &format!("{key}.degrees"),
            360.0,
            limits::ORBIT_DEGREES,
        )?;
        let axis = self.axis(&f.axis, &format!("{key}.axis"))?;
        Ok((*light.get_ref() as usize, Orbit { axis, degrees }))
    }

    /// `[[animation.sweep]]` number i: a path the scene has, and both ends valid for it.
    fn sweep(&self, i: usize, sw: &Spanned<FileSweep>, scene: &Scene) -> Result<Sweep> {
        let key = format!("animation.sweep[{i}]");
        let f = sw.get_ref();
        let (Some(path), Some(_), Some(_)) = (&f.path, &f.from, &f.to) else {
            return Err(self.err(sw.span(), &key, "a sweep needs path, from and to"));
        };
        let end = |v: &S<f64>, name: &str| {
            self.num(
                v,
                &format!("{key}.{name}"),
                0.0,
                |x| x.abs() < 1e30,
                "a number",
            )
        };
        let sweep = Sweep {
            path: path.get_ref().clone(),
            from: end(&f.from, "from")?,
            to: end(&f.to, "to")?,
        };
        crate::scene::animate::check_sweep(scene, &sweep)
            .map_err(|e| self.err(path.span(), &format!("{key}.path"), e))?;
        Ok(sweep)
    }
}
