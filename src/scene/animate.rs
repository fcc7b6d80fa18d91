//! Animation: what changes from frame to frame of a dump. A camera orbit, light orbits, and
//! linear sweeps of any numeric scene value named by its path (docs/scene-format.md,
//! "Animation"). Frame i of N is the scene at t = i / (N - 1).

use glam::{Quat, Vec3};

use crate::error::{Error, Result};
use crate::scene::{LightKind, Projection, Scene, limits};

/// A rotation over the whole run: `degrees` about `axis` through the camera's target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub axis: Vec3,
    pub degrees: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    pub path: String,
    pub from: f32,
    pub to: f32,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Animation {
    /// Frames when the command line does not say.
    pub frames: Option<u32>,
    pub camera_orbit: Option<Orbit>,
    /// (light index, orbit)
    pub light_orbits: Vec<(usize, Orbit)>,
    pub sweeps: Vec<Sweep>,
}

impl Animation {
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

/// t of frame `i` of `n`.
pub fn frame_t(i: u64, n: u64) -> f32 {
    if n <= 1 {
        0.0
    } else {
        (i as f64 / (n - 1) as f64) as f32
    }
}

/// The scene at t.
pub fn apply(base: &Scene, anim: &Animation, t: f32) -> Scene {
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
pub fn check_sweep(scene: &Scene, sw: &Sweep) -> Result<()> {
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
pub fn set(s: &mut Scene, path: &str, v: f32) -> Result<()> {
    let parts: Vec<&str> = path.split('.').collect();
    let bad_path = || {
        Error::input(format!(
            "sweep path `{path}`: not a numeric scene value; paths are {PATHS}"
        ))
    };
    let range = |ok: bool, what: &str| {
        if ok {
            Ok(())
        } else {
            Err(Error::input(format!("sweep {path} = {v}: expected {what}")))
        }
    };
    let within = |l: limits::Limit| range(l.contains(v as f64), l.expected);
    let comp = |i: Option<&&str>, n: usize| -> Result<usize> {
        let c: usize = i.and_then(|c| c.parse().ok()).ok_or_else(bad_path)?;
        if c >= n {
            return Err(Error::input(format!(
                "sweep path `{path}`: component {c} out of range 0..{n}"
            )));
        }
        Ok(c)
    };
    let color = |c: &mut [f32; 4], i: Option<&&str>| -> Result<()> {
        let k = comp(i, 4)?;
        within(limits::COLOR)?;
        c[k] = v;
        Ok(())
    };
    let vec3 = |x: &mut Vec3, i: Option<&&str>| -> Result<()> {
        let k = comp(i, 3)?;
        x[k] = v;
        Ok(())
    };
    match parts.as_slice() {
        ["image", "background", ..] if parts.len() == 3 => {
            color(&mut s.image.background, parts.get(2))
        }
        ["camera", key @ ("eye" | "target" | "up"), _] => {
            let c = &mut s.camera;
            vec3(
                match *key {
                    "eye" => &mut c.eye,
                    "target" => &mut c.target,
                    _ => &mut c.up,
                },
                parts.get(2),
            )
        }
        ["camera", "fov_y"] => match &mut s.camera.projection {
            Projection::Perspective { fov_y } => {
                within(limits::FOV_Y)?;
                *fov_y = v;
                Ok(())
            }
            _ => Err(Error::input(format!(
                "sweep {path}: the camera is orthographic"
            ))),
        },
        ["camera", "ortho_height"] => match &mut s.camera.projection {
            Projection::Orthographic { height } => {
                within(limits::ORTHO_HEIGHT)?;
                *height = v;
                Ok(())
            }
            _ => Err(Error::input(format!(
                "sweep {path}: the camera is perspective"
            ))),
        },
        ["camera", "near"] => {
            range(v > 0.0 && v < s.camera.far, "0 < near < camera.far")?;
            s.camera.near = v;
            Ok(())
        }
        ["camera", "far"] => {
            range(v > s.camera.near, "far > camera.near")?;
            s.camera.far = v;
            Ok(())
        }
        ["lighting", "global_ambient", _] => color(&mut s.lighting.global_ambient, parts.get(2)),
        ["light", i, key, rest @ ..] => {
            let n = s.lights.len();
            let l = i
                .parse::<usize>()
                .ok()
                .and_then(|i| s.lights.get_mut(i))
                .ok_or_else(|| {
                    Error::input(format!(
                        "sweep path `{path}`: the scene has {n} lights (numbered from 0)"
                    ))
                })?;
            match (*key, rest) {
                ("position", [_]) => vec3(&mut l.position, rest.first()),
                ("direction", [_]) => {
                    vec3(&mut l.direction, rest.first())?;
                    l.direction = l.direction.try_normalize().ok_or_else(|| {
                        Error::input(format!("sweep {path} = {v}: the direction becomes zero"))
                    })?;
                    Ok(())
                }
                ("ambient", [_]) => color(&mut l.ambient, rest.first()),
                ("diffuse", [_]) => color(&mut l.diffuse, rest.first()),
                ("specular", [_]) => color(&mut l.specular, rest.first()),
                ("attenuation", [_]) => {
                    let k = comp(rest.first(), 3)?;
                    within(limits::ATTENUATION)?;
                    l.attenuation[k] = v;
                    range(
                        l.attenuation.iter().any(|a| *a > 0.0),
                        "attenuation factors not all 0",
                    )
                }
                ("cutoff", []) if l.kind == LightKind::Spot => {
                    within(limits::CUTOFF)?;
                    l.cutoff = v;
                    Ok(())
                }
                ("exponent", []) if l.kind == LightKind::Spot => {
                    within(limits::EXPONENT)?;
                    l.exponent = v;
                    Ok(())
                }
                ("cutoff" | "exponent", []) => Err(Error::input(format!(
                    "sweep path `{path}`: light {i} is not a spot light"
                ))),
                _ => Err(bad_path()),
            }
        }
        ["material", name, key, rest @ ..] => {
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
            match (*key, rest) {
                ("ambient", [_]) => color(&mut m.ambient, rest.first()),
                ("diffuse", [_]) => color(&mut m.diffuse, rest.first()),
                ("specular", [_]) => color(&mut m.specular, rest.first()),
                ("emission", [_]) => color(&mut m.emission, rest.first()),
                ("shininess", []) => {
                    within(limits::SHININESS)?;
                    m.shininess = v;
                    Ok(())
                }
                _ => Err(bad_path()),
            }
        }
        ["object", i, key, rest @ ..] => {
            let n = s.objects.len();
            let o = i
                .parse::<usize>()
                .ok()
                .and_then(|i| s.objects.get_mut(i))
                .ok_or_else(|| {
                    Error::input(format!(
                        "sweep path `{path}`: the scene has {n} objects (numbered from 0)"
                    ))
                })?;
            match (*key, rest) {
                ("translate", [_]) => vec3(&mut o.translate, rest.first()),
                ("rotate", [_]) => vec3(&mut o.rotate, rest.first()),
                ("scale", []) => {
                    range(v != 0.0, "a non-zero scale")?;
                    o.scale = Vec3::splat(v);
                    Ok(())
                }
                ("scale", [_]) => {
                    range(v != 0.0, "a non-zero scale")?;
                    vec3(&mut o.scale, rest.first())
                }
                _ => Err(bad_path()),
            }
        }
        _ => Err(bad_path()),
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
