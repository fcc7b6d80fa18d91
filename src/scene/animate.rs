//! Animation: what changes from frame to frame of a dump. A camera orbit, light orbits, and
//! linear sweeps of any numeric scene value named by its path (docs/scene-format.md,
//! "Animation"). Frame i of N is the scene at t = i / (N - 1), its last frame the end state; a
//! loop (by default: only orbits, each a whole number of turns) ends before it, t = i / N, so
//! the last frame does not repeat the first and the sequence plays in a loop without a stutter.

use glam::{Quat, Vec3};

use crate::error::{Error, Result};
use crate::scene::{LightKind, Projection, Scene, limits};

/// A rotation over the whole run: `degrees` about `axis` through the camera's target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// The axis the camera turns about (through the target).
    pub axis: Vec3,
    /// How far it turns over the animation.
    pub degrees: f32,
}

/// A scene value swept from one number to another over the animation.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The value's path in the scene (`lights.0.position.x`).
    pub path: String,
    pub(crate) from: f32,
    pub(crate) to: f32,
}

/// How a scene changes from frame to frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Animation {
    /// Frames when the command line does not say.
    pub frames: Option<u32>,
    /// Frames per second of its playback: a dump's video (`--fps` overrides), the viewer's
    /// Space. None: 30.
    pub fps: Option<f32>,
    /// The camera's turn, if any.
    pub camera_orbit: Option<Orbit>,
    /// (light index, orbit)
    pub light_orbits: Vec<(usize, Orbit)>,
    /// The values swept.
    pub sweeps: Vec<Sweep>,
    /// Whether the run is a loop with an exclusive end (None: `is_full_turn`).
    pub looped: Option<bool>,
}

impl Animation {
    /// Only orbits, each a whole, nonzero number of turns: the end state is the start state.
    pub(crate) fn is_full_turn(&self) -> bool {
        let whole = |o: &Orbit| o.degrees != 0.0 && (o.degrees / 360.0).fract() == 0.0;
        let orbits: Vec<&Orbit> = self
            .camera_orbit
            .iter()
            .chain(self.light_orbits.iter().map(|(_, o)| o))
            .collect();
        self.sweeps.is_empty() && !orbits.is_empty() && orbits.into_iter().all(whole)
    }

    /// Is the end exclusive (a loop)?
    pub(crate) fn loops(&self) -> bool {
        self.looped.unwrap_or_else(|| self.is_full_turn())
    }

    /// t of frame `i` of `n`: i / (n - 1), or for a loop i / n.
    pub(crate) fn frame_t(&self, i: u64, n: u64) -> f32 {
        if self.loops() {
            (i as f64 / n.max(1) as f64) as f32
        } else {
            frame_t(i, n)
        }
    }

    /// Whether nothing changes.
    pub fn is_empty(&self) -> bool {
        self.camera_orbit.is_none() && self.light_orbits.is_empty() && self.sweeps.is_empty()
    }

    /// Names and values of what this animation changes at t, for the manifest.
    pub fn values(&self, t: f32) -> Vec<(String, f32)> {
        let mut v = Vec::new();
        if let Some(o) = self.camera_orbit {
            v.push(("camera_orbit_degrees".to_string(), o.degrees * t));
        }
        for (i, o) in &self.light_orbits {
            v.push((format!("light_orbit_{i}_degrees"), o.degrees * t));
        }
        for s in &self.sweeps {
            v.push((s.path.clone(), lerp(s.from, s.to, t)));
        }
        v
    }
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// t of frame `i` of `n`, the last frame at t = 1 (see `Animation::frame_t` for loops).
pub(crate) fn frame_t(i: u64, n: u64) -> f32 {
    if n <= 1 {
        0.0
    } else {
        (i as f64 / (n - 1) as f64) as f32
    }
}

/// The scene at t.
pub(crate) fn apply(base: &Scene, anim: &Animation, t: f32) -> Scene {
    let mut s = base.clone();
    let pivot = base.camera.target;
    if let Some(o) = anim.camera_orbit {
        let q = Quat::from_axis_angle(o.axis, (o.degrees * t).to_radians());
        s.camera.eye = pivot + q * (base.camera.eye - pivot);
        s.camera.up = q * base.camera.up;
    }
    for (i, o) in &anim.light_orbits {
        let q = Quat::from_axis_angle(o.axis, (o.degrees * t).to_radians());
        let l = &mut s.lights[*i];
        l.position = pivot + q * (base.lights[*i].position - pivot);
        l.direction = (q * base.lights[*i].direction).normalize();
    }
    for sw in &anim.sweeps {
        set(&mut s, &sw.path, lerp(sw.from, sw.to, t))
            .expect("sweep paths are checked when parsed");
    }
    s
}

/// Check a sweep against the scene: the path exists and both ends are valid values for it.
pub(crate) fn check_sweep(scene: &Scene, sw: &Sweep) -> Result<()> {
    let mut s = scene.clone();
    set(&mut s, &sw.path, sw.from)?;
    set(&mut s, &sw.path, sw.to)?;
    Ok(())
}

/// Check a light orbit against the scene.
pub fn check_light_orbit(scene: &Scene, light: usize) -> Result<()> {
    if light >= scene.lights.len() {
        return Err(Error::input(format!(
            "light {light}: the scene has {} lights (numbered from 0)",
            scene.lights.len()
        )));
    }
    Ok(())
}

/// Parse `PATH=FROM:TO` (the command line's --sweep).
pub fn parse_sweep(s: &str) -> std::result::Result<Sweep, String> {
    let bad =
        || format!("expected PATH=FROM:TO such as material.brass.shininess=1:128, found `{s}`");
    let (path, range) = s.split_once('=').ok_or_else(bad)?;
    let (a, b) = range.split_once(':').ok_or_else(bad)?;
    let from: f32 = a.trim().parse().map_err(|_| bad())?;
    let to: f32 = b.trim().parse().map_err(|_| bad())?;
    if !from.is_finite() || !to.is_finite() {
        return Err(bad());
    }
    Ok(Sweep {
        path: path.trim().to_string(),
        from,
        to,
    })
}

const PATHS: &str = "image.background.C, camera.{eye,target,up}.C, camera.{fov_y,ortho_height,near,far}, \
lighting.global_ambient.C, light.I.{position,direction,ambient,diffuse,specular,attenuation}.C, light.I.{cutoff,exponent}, \
material.NAME.{ambient,diffuse,specular,emission}.C, material.NAME.shininess, object.I.{translate,rotate}.C, object.I.scale[.C] \
(C a component index from 0)";

/// Set the value a path names; errors say what is wrong with the path or the value.
pub(crate) fn set(s: &mut Scene, path: &str, v: f32) -> Result<()> {
    let parts: Vec<&str> = path.split('.').collect();
    let at = Setter { path, v };
    match parts.as_slice() {
        ["image", "background", c] => at.color(&mut s.image.background, c),
        ["camera", rest @ ..] => at.camera(&mut s.camera, rest),
        ["lighting", "global_ambient", c] => at.color(&mut s.lighting.global_ambient, c),
        ["light", i, rest @ ..] => {
            let n = s.lights.len();
            let l = at.index(i, &mut s.lights, n, "lights")?;
            at.light(l, i, rest)
        }
        ["material", name, rest @ ..] => {
            let known: Vec<String> = s.materials.iter().map(|(n, _)| n.clone()).collect();
            let m = s
                .materials
                .iter_mut()
                .find(|(n, _)| n == name)
                .map(|(_, m)| m)
                .ok_or_else(|| {
                    Error::input(format!(
                        "sweep path `{path}`: no material named `{name}` (defined: {})",
                        if known.is_empty() {
                            "none".into()
                        } else {
                            known.join(", ")
                        }
                    ))
                })?;
            at.material(m, rest)
        }
        ["object", i, rest @ ..] => {
            let n = s.objects.len();
            let o = at.index(i, &mut s.objects, n, "objects")?;
            at.object(o, rest)
        }
        _ => Err(at.bad_path()),
    }
}

/// One `set`: the path (for messages) and the value, with the checks every key shares.
struct Setter<'a> {
    path: &'a str,
    v: f32,
}

impl Setter<'_> {
    fn bad_path(&self) -> Error {
        Error::input(format!(
            "sweep path `{}`: not a numeric scene value; paths are {PATHS}",
            self.path
        ))
    }

    fn range(&self, ok: bool, what: &str) -> Result<()> {
        if ok {
            Ok(())
        } else {
            Err(Error::input(format!(
                "sweep {} = {}: expected {what}",
                self.path, self.v
            )))
        }
    }

    fn within(&self, l: limits::Limit) -> Result<()> {
        self.range(l.contains(self.v as f64), l.expected)
    }

    /// Component `c` of a vector of `n`.
    fn comp(&self, c: &str, n: usize) -> Result<usize> {
        let c: usize = c.parse().map_err(|_| self.bad_path())?;
        if c >= n {
            return Err(Error::input(format!(
                "sweep path `{}`: component {c} out of range 0..{n}",
                self.path
            )));
        }
        Ok(c)
    }

    /// Item `i` of a scene list of `n` `what`s.
    fn index<'t, T>(&self, i: &str, list: &'t mut [T], n: usize, what: &str) -> Result<&'t mut T> {
        i.parse::<usize>()
            .ok()
            .and_then(|i| list.get_mut(i))
            .ok_or_else(|| {
                Error::input(format!(
                    "sweep path `{}`: the scene has {n} {what} (numbered from 0)",
                    self.path
                ))
            })
    }

    fn color(&self, c: &mut [f32; 4], i: &str) -> Result<()> {
        let k = self.comp(i, 4)?;
        self.within(limits::COLOR)?;
        c[k] = self.v;
        Ok(())
    }

    fn vec3(&self, x: &mut Vec3, i: &str) -> Result<()> {
        let k = self.comp(i, 3)?;
        x[k] = self.v;
        Ok(())
    }

    fn camera(&self, c: &mut crate::scene::Camera, rest: &[&str]) -> Result<()> {
        let (path, v) = (self.path, self.v);
        match rest {
            ["eye", i] => self.vec3(&mut c.eye, i),
            ["target", i] => self.vec3(&mut c.target, i),
            ["up", i] => self.vec3(&mut c.up, i),
            ["fov_y"] => match &mut c.projection {
                Projection::Perspective { fov_y } => {
                    self.within(limits::FOV_Y)?;
                    *fov_y = v;
                    Ok(())
                }
                _ => Err(Error::input(format!(
                    "sweep {path}: the camera is orthographic"
                ))),
            },
            ["ortho_height"] => match &mut c.projection {
                Projection::Orthographic { height } => {
                    self.within(limits::ORTHO_HEIGHT)?;
                    *height = v;
                    Ok(())
                }
                _ => Err(Error::input(format!(
                    "sweep {path}: the camera is perspective"
                ))),
            },
            ["near"] => {
                self.range(v > 0.0 && v < c.far, "0 < near < camera.far")?;
                c.near = v;
                Ok(())
            }
            ["far"] => {
                self.range(v > c.near, "far > camera.near")?;
                c.far = v;
                Ok(())
            }
            _ => Err(self.bad_path()),
        }
    }

    fn light(&self, l: &mut crate::scene::Light, i: &str, rest: &[&str]) -> Result<()> {
        let (path, v) = (self.path, self.v);
        match rest {
            ["position", c] => self.vec3(&mut l.position, c),
            ["direction", c] => {
                self.vec3(&mut l.direction, c)?;
                l.direction = l.direction.try_normalize().ok_or_else(|| {
                    Error::input(format!("sweep {path} = {v}: the direction becomes zero"))
                })?;
                Ok(())
            }
            ["ambient", c] => self.color(&mut l.ambient, c),
            ["diffuse", c] => self.color(&mut l.diffuse, c),
            ["specular", c] => self.color(&mut l.specular, c),
            ["attenuation", c] => {
                let k = self.comp(c, 3)?;
                self.within(limits::ATTENUATION)?;
                l.attenuation[k] = v;
                self.range(
                    l.attenuation.iter().any(|a| *a > 0.0),
                    "attenuation factors not all 0",
                )
            }
            ["cutoff"] if l.kind == LightKind::Spot => {
                self.within(limits::CUTOFF)?;
                l.cutoff = v;
                Ok(())
            }
            ["exponent"] if l.kind == LightKind::Spot => {
                self.within(limits::EXPONENT)?;
                l.exponent = v;
                Ok(())
            }
            ["cutoff" | "exponent"] => Err(Error::input(format!(
                "sweep path `{path}`: light {i} is not a spot light"
            ))),
            _ => Err(self.bad_path()),
        }
    }

    fn material(&self, m: &mut crate::scene::Material, rest: &[&str]) -> Result<()> {
        match rest {
            ["ambient", c] => self.color(&mut m.ambient, c),
            ["diffuse", c] => self.color(&mut m.diffuse, c),
            ["specular", c] => self.color(&mut m.specular, c),
            ["emission", c] => self.color(&mut m.emission, c),
            ["shininess"] => {
                self.within(limits::SHININESS)?;
                m.shininess = self.v;
                Ok(())
            }
            _ => Err(self.bad_path()),
        }
    }

    fn object(&self, o: &mut crate::scene::Object, rest: &[&str]) -> Result<()> {
        match rest {
            ["translate", c] => self.vec3(&mut o.translate, c),
            ["rotate", c] => self.vec3(&mut o.rotate, c),
            ["scale"] => {
                self.range(self.v != 0.0, "a non-zero scale")?;
                o.scale = Vec3::splat(self.v);
                Ok(())
            }
            ["scale", c] => {
                self.range(self.v != 0.0, "a non-zero scale")?;
                self.vec3(&mut o.scale, c)
            }
            _ => Err(self.bad_path()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        crate::scene::format::parse_str(
            "[[light]]\ntype = \"spot\"\nposition = [0, 2, 0]\ndirection = [0, -1, 0]\n[material.brass]\nshininess = 10\n[[object]]\nmesh = { cube = {} }\n",
            "t.toml",
            ".".into(),
        )
        .unwrap()
    }

    #[test]
    fn sweeps_set_the_named_values() {
        let base = scene();
        let anim = Animation {
            sweeps: vec![
                parse_sweep("material.brass.shininess=1:128").unwrap(),
                parse_sweep("light.0.cutoff=5:60").unwrap(),
                parse_sweep("object.0.rotate.1=0:360").unwrap(),
            ],
            ..Default::default()
        };
        for sw in &anim.sweeps {
            check_sweep(&base, sw).unwrap();
        }
        let end = apply(&base, &anim, 1.0);
        assert_eq!(end.materials[0].1.shininess, 128.0);
        assert_eq!(end.lights[0].cutoff, 60.0);
        assert_eq!(end.objects[0].rotate.y, 360.0);
        let mid = apply(&base, &anim, 0.5);
        assert_eq!(mid.materials[0].1.shininess, 64.5);
        assert_eq!(apply(&base, &anim, 0.0).lights[0].cutoff, 5.0);
        assert_eq!(frame_t(0, 10), 0.0);
        assert_eq!(frame_t(9, 10), 1.0);
        assert_eq!(frame_t(0, 1), 0.0);
        // A whole turn loops: the last of 4 frames is at 270 degrees, not 360 again.
        let turn = Animation {
            camera_orbit: Some(Orbit {
                axis: Vec3::Y,
                degrees: 360.0,
            }),
            ..Animation::default()
        };
        let degrees: Vec<f32> = (0..4)
            .map(|i| turn.values(turn.frame_t(i, 4))[0].1)
            .collect();
        assert_eq!(degrees, [0.0, 90.0, 180.0, 270.0]);
        // Not a loop: a quarter turn, a sweep beside a turn, or asked not to.
        let quarter = Animation {
            camera_orbit: Some(Orbit {
                axis: Vec3::Y,
                degrees: 90.0,
            }),
            ..Animation::default()
        };
        assert_eq!(quarter.frame_t(3, 4), 1.0);
        let swept = Animation {
            sweeps: vec![parse_sweep("material.m.shininess=1:128").unwrap()],
            ..turn.clone()
        };
        assert_eq!(swept.frame_t(3, 4), 1.0);
        let no = Animation {
            looped: Some(false),
            ..turn.clone()
        };
        assert_eq!(no.frame_t(3, 4), 1.0);
    }

    #[test]
    fn bad_paths_and_values_are_input_errors() {
        let base = scene();
        for (s, expect) in [
            ("material.bras.shininess=1:2", "no material named `bras`"),
            (
                "material.brass.shininess=1:200",
                "expected a number in 0..=128",
            ),
            ("light.3.cutoff=1:2", "the scene has 1 lights"),
            ("object.0.rotate.3=0:1", "component 3 out of range"),
            ("camera.zoom=1:2", "not a numeric scene value"),
            (
                "lighting.global_ambient.0=0:2",
                "a color component in 0..=1",
            ),
        ] {
            let e = check_sweep(&base, &parse_sweep(s).unwrap()).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains(expect), "{s}: {e}");
        }
        assert!(parse_sweep("material.brass.shininess").is_err());
        assert!(parse_sweep("x=1:nan").is_err());
    }

    #[test]
    fn a_full_orbit_returns_to_the_start() {
        let base = scene();
        let anim = Animation {
            camera_orbit: Some(Orbit {
                axis: Vec3::Y,
                degrees: 360.0,
            }),
            ..Default::default()
        };
        assert_eq!(apply(&base, &anim, 0.0).camera, base.camera);
        let quarter = apply(&base, &anim, 0.25).camera.eye;
        assert!(
            (quarter - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5,
            "{quarter}"
        );
        assert!((apply(&base, &anim, 1.0).camera.eye - base.camera.eye).length() < 1e-5);
    }
}
