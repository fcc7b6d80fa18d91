//! Meshes: procedural shapes with exact analytic normals, and OBJ/MTL files through tobj.
//!
//! Every mesh is indexed: each distinct vertex once, triangles as three indices. Both backends
//! consume the same two arrays: the GPU draws them with an index buffer (the smooth modes) and
//! the CPU model shades each vertex once. Flat shading lights each triangle's first (provoking)
//! corner with the triangle's geometric normal, which `face_normal` computes from the positions.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::Material;
use crate::error::{Error, Place, Result};
use crate::files::{self, Confine, Kind};

/// One vertex, as the vertex shader reads it (binding 0, locations 0 and 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space unit normal: the vertex normal (smooth shading); in the flat stream the GPU
    /// draws, the geometric normal of the corner's triangle.
    pub normal: [f32; 3],
}

/// An indexed triangle mesh. Counter-clockwise triangles (seen from outside) are front faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Each distinct (position, normal) once, every one referenced by some triangle.
    pub vertices: Vec<Vertex>,
    /// Vertex indices, three per triangle, counter-clockwise from the front.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Triangles in the mesh.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Triangle `t`'s three corners, in order.
    pub fn corners(&self, t: usize) -> [Vertex; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// Object-space unit geometric normal of triangle `t`, the normal flat shading lights with.
    /// A zero-area triangle (it rasterizes to nothing) takes its first corner's vertex normal,
    /// so no NaN reaches the shaders.
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let c = self.corners(t);
        let p = c.map(|v| Vec3::from(v.position));
        face_normal(p[0], p[1], p[2]).unwrap_or(Vec3::from(c[0].normal))
    }

    /// The triangle list flat shading draws, for triangles `range`: three corners a triangle,
    /// each with the triangle's face normal as its normal (a shared vertex would need several).
    pub(crate) fn flat_corners(&self, range: std::ops::Range<usize>) -> Vec<Vertex> {
        let mut out = Vec::with_capacity(3 * range.len());
        for t in range {
            let face = self.face_normal(t).to_array();
            for &i in &self.triangles[t] {
                out.push(Vertex {
                    position: self.vertices[i as usize].position,
                    normal: face,
                });
            }
        }
        out
    }

    /// Build from indexed data with one normal per position. Unreferenced positions are
    /// dropped, so every vertex of the mesh is drawn.
    pub(crate) fn from_indexed(positions: &[Vec3], normals: &[Vec3], indices: &[[u32; 3]]) -> Mesh {
        const UNSEEN: u32 = u32::MAX;
        let mut remap = vec![UNSEEN; positions.len()];
        let mut vertices = Vec::new();
        let triangles = indices
            .iter()
            .map(|tri| {
                tri.map(|i| {
                    let r = &mut remap[i as usize];
                    if *r == UNSEEN {
                        *r = vertices.len() as u32;
                        vertices.push(Vertex {
                            position: positions[i as usize].to_array(),
                            normal: normals[i as usize].to_array(),
                        });
                    }
                    *r
                })
            })
            .collect();
        Mesh {
            vertices,
            triangles,
        }
    }
}

/// Collects distinct vertices where one position may carry several normals (OBJ files with
/// `vn`): the same position index with the same normal bits is one vertex.
#[derive(Default)]
struct Builder {
    vertices: Vec<Vertex>,
    seen: HashMap<(u32, [u32; 3]), u32>,
}

impl Builder {
    fn vertex(&mut self, position_index: u32, v: Vertex) -> u32 {
        let key = (position_index, v.normal.map(f32::to_bits));
        *self.seen.entry(key).or_insert_with(|| {
            self.vertices.push(v);
            (self.vertices.len() - 1) as u32
        })
    }
}

/// Unit normal of the counter-clockwise triangle (a, b, c), or None for a zero-area triangle.
pub fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Option<Vec3> {
    let n = (b - a).cross(c - a);
    let len = n.length();
    (len > 0.0 && len.is_finite()).then(|| n / len)
}

/// Where a mesh comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    /// OBJ file, path relative to the scene file's directory.
    Obj(PathBuf),
    /// Radius 1, centred at the origin, poles on the Y axis.
    Sphere {
        /// Bands from pole to pole.
        stacks: u32,
        /// Segments around the Y axis.
        slices: u32,
    },
    /// 2x2 square in the XZ plane, normal +Y.
    Plane {
        /// Squares along each side.
        divisions: u32,
    },
    /// 2x2x2 cube, face normals.
    Cube,
    /// Major radius 1 in the XZ plane.
    Torus {
        /// Segments around the ring.
        rings: u32,
        /// Segments around the tube.
        sides: u32,
        /// The tube's radius (the ring's is 1).
        minor_radius: f32,
    },
}

/// The most triangles one procedural mesh may have: bounds memory and time for absurd parameters.
pub(crate) const MAX_TRIANGLES: u64 = 16 << 20;

/// Memory a triangle takes at its peak, generated and uploaded (vertices, indices, the flat
/// corners, the staging copy): measured 105 bytes on a 4M-triangle render (docs/performance.md).
pub(crate) const BYTES_PER_TRIANGLE: u64 = 128;

impl MeshSource {
    /// Triangles the procedural mesh will have (None for OBJ files).
    pub(crate) fn procedural_triangles(&self) -> Option<u64> {
        Some(match *self {
            MeshSource::Obj(_) => return None,
            MeshSource::Sphere { stacks, slices } => 2 * slices as u64 * (stacks as u64 - 1),
            MeshSource::Plane { divisions } => 2 * divisions as u64 * divisions as u64,
            MeshSource::Cube => 12,
            MeshSource::Torus { rings, sides, .. } => 2 * rings as u64 * sides as u64,
        })
    }
}

/// A loaded mesh with the material its file assigned (OBJ with MTL), if any.
pub(crate) struct Part {
    pub mesh: Mesh,
    pub material: Option<Material>,
}

/// Generate the mesh, or load it from the OBJ file (a path relative to `base_dir`, the scene
/// file's folder), which must resolve inside `confine` when given (a suite's case).
pub(crate) fn load(
    source: &MeshSource,
    base_dir: &Path,
    confine: Option<&Confine>,
) -> Result<Vec<Part>> {
    let procedural = |mesh| {
        Ok(vec![Part {
            mesh,
            material: None,
        }])
    };
    if let Some(t) = source.procedural_triangles() {
        // Refused before generating: an allocation past the memory would abort, not fail.
        let (budget, why) = crate::memory::budget();
        if t * BYTES_PER_TRIANGLE > budget {
            return Err(Error::input(format!(
                "{t} triangles need about {}, over the memory budget of {} ({why}); make the mesh smaller, or raise --max-memory",
                crate::memory::gib(t * BYTES_PER_TRIANGLE),
                crate::memory::gib(budget)
            )));
        }
    }
    match *source {
        MeshSource::Obj(ref path) => load_obj(&base_dir.join(path), confine),
        MeshSource::Sphere { stacks, slices } => procedural(sphere(stacks, slices)),
        MeshSource::Plane { divisions } => procedural(plane(divisions)),
        MeshSource::Cube => procedural(cube()),
        MeshSource::Torus {
            rings,
            sides,
            minor_radius,
        } => procedural(torus(rings, sides, minor_radius)),
    }
}

/// UV sphere: `stacks` bands from pole to pole, `slices` around Y. Poles get one triangle per slice.
pub(crate) fn sphere(stacks: u32, slices: u32) -> Mesh {
    use std::f32::consts::PI;
    let mut positions = Vec::new();
    for i in 0..=stacks {
        let theta = PI * i as f32 / stacks as f32; // from +Y down
        for j in 0..=slices {
            let phi = 2.0 * PI * j as f32 / slices as f32;
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            // phi grows from +Z towards +X, so (i, j) -> (i+1, j) -> (i, j+1) is counter-clockwise
            // seen from outside.
            positions.push(Vec3::new(st * sp, ct, st * cp));
        }
    }
    let row = slices + 1;
    let mut indices = Vec::new();
    for i in 0..stacks {
        for j in 0..slices {
            let a = i * row + j;
            let b = (i + 1) * row + j;
            if i != 0 {
                indices.push([a, b, a + 1]);
            }
            if i + 1 != stacks {
                indices.push([a + 1, b, b + 1]);
            }
        }
    }
    // Analytic normals: the unit position itself.
    Mesh::from_indexed(&positions, &positions, &indices)
}

/// 2x2 square in XZ centred at the origin, facing +Y, divided into `divisions`^2 quads.
pub(crate) fn plane(divisions: u32) -> Mesh {
    let n = divisions;
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let x = -1.0 + 2.0 * j as f32 / n as f32;
            let z = -1.0 + 2.0 * i as f32 / n as f32;
            positions.push(Vec3::new(x, 0.0, z));
        }
    }
    let normals = vec![Vec3::Y; positions.len()];
    let row = n + 1;
    let mut indices = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * row + j; // (x, z)
            let b = a + row; // (x, z + dz)
            // Counter-clockwise seen from +Y.
            indices.push([a, b, a + 1]);
            indices.push([a + 1, b, b + 1]);
        }
    }
    Mesh::from_indexed(&positions, &normals, &indices)
}

/// 2x2x2 cube centred at the origin with one normal per face.
pub(crate) fn cube() -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut indices = Vec::new();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            // Two tangents with u x v = n, so the quad below winds counter-clockwise seen from outside.
            let u = Vec3::new(n.y, n.z, n.x); // a cyclic permutation is perpendicular to n
            let v = n.cross(u);
            let base = positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(n + u * su + v * sv);
                normals.push(n);
            }
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
        }
    }
    Mesh::from_indexed(&positions, &normals, &indices)
}

/// Torus about Y: major radius 1, `rings` segments around Y, `sides` around the tube.
pub(crate) fn torus(rings: u32, sides: u32, minor_radius: f32) -> Mesh {
    use std::f32::consts::PI;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..=rings {
        let u = 2.0 * PI * i as f32 / rings as f32;
        let (su, cu) = u.sin_cos();
        let centre = Vec3::new(cu, 0.0, -su);
        for j in 0..=sides {
            let w = 2.0 * PI * j as f32 / sides as f32;
            let (sw, cw) = w.sin_cos();
            let n = centre * cw + Vec3::Y * sw;
            positions.push(centre + n * minor_radius);
            normals.push(n);
        }
    }
    let row = sides + 1;
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..sides {
            let a = i * row + j;
            let b = (i + 1) * row + j;
            indices.push([a, b, a + 1]);
            indices.push([a + 1, b, b + 1]);
        }
    }
    Mesh::from_indexed(&positions, &normals, &indices)
}

/// Load an OBJ file: polygons triangulated, one part per material group. Its MTL files are
/// read by the rule of every file a scene names (files.rs), by litmus rather than by tobj,
/// which would open them itself: one outside the suite, or malformed, is an error; one that
/// cannot be read (missing, a device, too large) a warning, and the default material applies.
fn load_obj(path: &Path, confine: Option<&Confine>) -> Result<Vec<Part>> {
    let shown = path.display().to_string();
    let text = read_obj_text(path, &shown, confine)?;
    super::objcheck::check(&text, &shown)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let fatal: RefCell<Option<Error>> = RefCell::new(None);
    let warned = Cell::new(false);
    let load_mtl = |lib: &Path| -> tobj::MTLLoadResult {
        let file = dir.join(lib);
        let fail = |e: Error| {
            fatal
                .borrow_mut()
                .get_or_insert(e.within(Some(&Place::file(shown.clone())), "mtllib"));
            Err(tobj::LoadError::OpenFileFailed)
        };
        if let Some(c) = confine {
            if let Err(e) = files::check_inside(&file, c) {
                return fail(e);
            }
        }
        let bytes = match files::read_named(&file, Kind::Mtl, confine) {
            Ok(b) => b,
            Err(e) => {
                warned.set(true);
                log::warn!("{shown}: materials not loaded (the default material applies): {e}");
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        let mtl = String::from_utf8_lossy(&bytes);
        // tobj panics on some malformed MTL lines: they are located errors instead.
        if let Err(e) = super::objcheck::check_mtl(&mtl, &file.display().to_string()) {
            return fail(e);
        }
        tobj::load_mtl_buf(&mut mtl.as_bytes())
    };
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    // A panic inside tobj is still an input error, not a crash.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut text.as_bytes(), &options, load_mtl)
    }))
    .map_err(|_| {
        Error::input(format!(
            "{shown}: not a valid OBJ/MTL file (the OBJ reader failed on it)"
        ))
    })?;
    if let Some(e) = fatal.into_inner() {
        return Err(e);
    }
    let (models, materials) =
        loaded.map_err(|e| Error::input(format!("{shown}: not a valid OBJ file: {e}")))?;
    let materials = materials.unwrap_or_else(|e| {
        // An MTL file that could not be read was named above already.
        if !warned.get() {
            log::warn!("{shown}: materials not loaded ({e}); the default material applies");
        }
        Vec::new()
    });
    let mut parts = Vec::new();
    for model in &models {
        if let Some(mesh) = model_mesh(model, &shown)? {
            let m = &model.mesh;
            let material = m.material_id.and_then(|id| materials.get(id)).map(from_mtl);
            parts.push(Part { mesh, material });
        }
    }
    if parts.is_empty() {
        return Err(Error::input(format!(
            "{shown}: the OBJ file has no triangles"
        )));
    }
    Ok(parts)
}

/// The files an OBJ mesh reads: itself and the MTL files it names (as tobj reads `mtllib`:
/// the rest of the line, relative to the OBJ), for a viewer to watch. An unreadable OBJ names
/// only itself.
pub fn obj_files(path: &Path, confine: Option<&Confine>) -> Vec<PathBuf> {
    let mut files = vec![path.to_path_buf()];
    if let Ok(bytes) = files::read_named(path, Kind::Mesh, confine) {
        let dir = path.parent().unwrap_or(Path::new("."));
        for line in String::from_utf8_lossy(&bytes).lines() {
            if let Some(lib) = line.trim_start().strip_prefix("mtllib ") {
                files.push(dir.join(lib.trim()));
            }
        }
    }
    files
}

/// The OBJ file's text: read by the rule of every file a scene names, UTF-8.
fn read_obj_text(path: &Path, shown: &str, confine: Option<&Confine>) -> Result<String> {
    let bytes = files::read_named(path, Kind::Mesh, confine)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{shown}: not a text OBJ file (invalid UTF-8 at byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// One OBJ object as a triangle list (None when it has no triangles): its own normals where
/// the file gives one per corner, else area-weighted smooth normals.
fn model_mesh(model: &tobj::Model, shown: &str) -> Result<Option<Mesh>> {
    let m = &model.mesh;
    let count = m.positions.len() / 3;
    let positions: Vec<Vec3> = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
    if positions.iter().any(|p| !p.is_finite()) {
        return Err(Error::input(format!(
            "{shown}: object `{}` has a non-finite position",
            model.name
        )));
    }
    let tris: Vec<[u32; 3]> = m
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    if let Some(bad) = m.indices.iter().find(|&&i| i as usize >= count) {
        return Err(Error::input(format!(
            "{shown}: object `{}` has vertex index {} but only {count} positions",
            model.name,
            bad + 1
        )));
    }
    if tris.is_empty() {
        return Ok(None);
    }
    if !m.normals.is_empty() && m.normal_indices.len() == m.indices.len() {
        return with_file_normals(model, &positions, &tris, shown).map(Some);
    }
    // Area-weighted smooth normals: the unnormalised cross product's length is twice the area.
    let mut acc = vec![Vec3::ZERO; count];
    for tri in &tris {
        let p = tri.map(|i| positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        for &i in tri {
            acc[i as usize] += n;
        }
    }
    let normals: Vec<Vec3> = acc
        .iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect();
    Ok(Some(Mesh::from_indexed(&positions, &normals, &tris)))
}

/// A triangle list with the file's per-corner normals; a zero-length normal falls back to the
/// face normal.
fn with_file_normals(
    model: &tobj::Model,
    positions: &[Vec3],
    tris: &[[u32; 3]],
    shown: &str,
) -> Result<Mesh> {
    let m = &model.mesh;
    let normals: Vec<Vec3> = m.normals.chunks_exact(3).map(Vec3::from_slice).collect();
    let mut builder = Builder::default();
    let mut triangles = Vec::with_capacity(tris.len());
    for (t, tri) in tris.iter().enumerate() {
        let p = tri.map(|i| positions[i as usize]);
        let mut n = [Vec3::ZERO; 3];
        for (k, nk) in n.iter_mut().enumerate() {
            let ni = m.normal_indices[t * 3 + k] as usize;
            let raw = *normals.get(ni).ok_or_else(|| {
                Error::input(format!(
                    "{shown}: object `{}` has normal index {} out of range",
                    model.name,
                    ni + 1
                ))
            })?;
            *nk = raw.try_normalize().unwrap_or(Vec3::ZERO);
        }
        let face = face_normal(p[0], p[1], p[2]).unwrap_or(n[0]);
        triangles.push([0, 1, 2].map(|k| {
            let nk = if n[k] == Vec3::ZERO { face } else { n[k] };
            let v = Vertex {
                position: p[k].to_array(),
                normal: nk.to_array(),
            };
            builder.vertex(tri[k], v)
        }));
    }
    Ok(Mesh {
        vertices: builder.vertices,
        triangles,
    })
}

/// MTL to material: Ka, Kd, Ks, Ke, Ns, d -> ambient, diffuse, specular, emission, shininess, alpha.
fn from_mtl(m: &tobj::Material) -> Material {
    let d = Material::default();
    let rgb =
        |c: Option<[f32; 3]>, default: [f32; 4]| c.map_or(default, |c| [c[0], c[1], c[2], 1.0]);
    let mut diffuse = rgb(m.diffuse, d.diffuse);
    diffuse[3] = m.dissolve.unwrap_or(1.0);
    let clamp = |c: [f32; 4]| {
        c.map(|x| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
    };
    Material {
        ambient: clamp(rgb(m.ambient, d.ambient)),
        diffuse: clamp(diffuse),
        specular: clamp(rgb(m.specular, d.specular)),
        emission: clamp(rgb(m.emissive, d.emission)),
        shininess: m
            .shininess
            .filter(|s| s.is_finite())
            .map_or(d.shininess, |s| s.clamp(0.0, 128.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_outward(mesh: &Mesh) {
        for t in 0..mesh.triangle_count() {
            let f = mesh.face_normal(t);
            for v in mesh.corners(t) {
                let n = Vec3::from(v.normal);
                assert!(f.dot(n) > 0.0, "face normal {f} against vertex normal {n}");
                assert!((n.length() - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn procedural_meshes_wind_counter_clockwise_from_outside() {
        for (mesh, source) in [
            (
                sphere(8, 12),
                MeshSource::Sphere {
                    stacks: 8,
                    slices: 12,
                },
            ),
            (plane(3), MeshSource::Plane { divisions: 3 }),
            (cube(), MeshSource::Cube),
            (
                torus(12, 8, 0.3),
                MeshSource::Torus {
                    rings: 12,
                    sides: 8,
                    minor_radius: 0.3,
                },
            ),
        ] {
            check_outward(&mesh);
            assert_eq!(
                mesh.triangle_count() as u64,
                source.procedural_triangles().unwrap()
            );
        }
    }

    #[test]
    fn cube_spans_minus_one_to_one() {
        let m = cube();
        for v in &m.vertices {
            for c in v.position {
                assert_eq!(c.abs(), 1.0);
            }
        }
    }
}

#[cfg(test)]
mod obj_tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn temp(tag: &str) -> crate::files::Scratch {
        crate::files::Scratch::new(&format!("obj-{tag}")).unwrap()
    }

    #[test]
    fn normals_come_from_the_file_or_are_area_weighted() {
        let scratch = temp("normals");
        let d = scratch.path();
        // Two faces sharing the edge 1-2: a big one in z = 0 and a small one tilted up.
        let base = "v 0 0 0\nv 4 0 0\nv 0 4 0\nv 1 1 1\n";
        let p = write(d, "smooth.obj", &format!("{base}f 1 2 3\nf 2 4 3\n"));
        let parts = load(&MeshSource::Obj(p), Path::new("/"), None).unwrap();
        let m = &parts[0].mesh;
        assert_eq!(m.triangle_count(), 2);
        assert_eq!(m.face_normal(0), Vec3::Z);
        // Four positions, each with one normal: four vertices, not six corners.
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        // Vertex 2 (index 1) is shared: its normal is the area-weighted mean of both faces.
        let shared = Vec3::from(m.vertices[1].normal);
        let n0 = (Vec3::new(4.0, 0.0, 0.0)).cross(Vec3::new(0.0, 4.0, 0.0));
        let n1 = (Vec3::new(1.0, 1.0, 1.0) - Vec3::new(4.0, 0.0, 0.0))
            .cross(Vec3::new(0.0, 4.0, 0.0) - Vec3::new(4.0, 0.0, 0.0));
        assert!((shared - (n0 + n1).normalize()).length() < 1e-6, "{shared}");
        // With vn in the file, those are used (normalized).
        let p = write(
            d,
            "given.obj",
            &format!("{base}vn 0 0 2\nvn 1 0 0\nf 1//1 2//2 3//1\n"),
        );
        let parts = load(&MeshSource::Obj(p), Path::new("/"), None).unwrap();
        let v = parts[0].mesh.corners(0);
        assert_eq!(v[0].normal, [0.0, 0.0, 1.0]);
        assert_eq!(v[1].normal, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn mtl_keys_map_to_the_material_and_quads_are_triangulated() {
        let scratch = temp("mtl");
        let d = scratch.path();
        write(
            d,
            "m.mtl",
            "newmtl shiny\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nKe 0.05 0.0 0.0\nNs 200\nd 0.5\n",
        );
        let p = write(
            d,
            "q.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl shiny\nf 1 2 3 4\n",
        );
        let parts = load(&MeshSource::Obj(p), Path::new("/"), None).unwrap();
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].mesh.triangle_count(), 2);
        let m = parts[0].material.unwrap();
        assert_eq!(m.ambient, [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(m.diffuse, [0.4, 0.5, 0.6, 0.5]);
        assert_eq!(m.specular, [0.7, 0.8, 0.9, 1.0]);
        assert_eq!(m.emission, [0.05, 0.0, 0.0, 1.0]);
        assert_eq!(m.shininess, 128.0, "Ns is clamped to 0..=128");
    }

    #[test]
    fn a_missing_mtl_is_a_warning_and_bad_files_are_input_errors() {
        let scratch = temp("bad");
        let d = scratch.path();
        let p = write(
            d,
            "nomtl.obj",
            "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
        );
        let parts = load(&MeshSource::Obj(p), Path::new("/"), None).unwrap();
        assert!(parts[0].material.is_none());
        let p = write(d, "empty.obj", "v 0 0 0\n");
        let e = load(&MeshSource::Obj(p), Path::new("/"), None)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.ends_with("empty.obj: the OBJ file has no faces (`f` lines)"),
            "{e}"
        );
        let e = load(&MeshSource::Obj(d.join("none.obj")), Path::new("/"), None)
            .err()
            .unwrap();
        assert_eq!(e.exit_code(), 2);
    }
}
