// The constants the shaders and the host share, defined once. build.rs includes this file and
// passes every entry of MACROS to each shader as a preprocessor macro (shaders/ use the names,
// never the numbers); the host uses the constants directly. The shader programs are listed here
// too, so build.rs compiles exactly the variants the pipelines ask for. A leaf module: no `use`,
// no inner attributes (build.rs `include!`s it).

/// Lights the per-frame uniform block holds (also the scene format's limit).
pub(crate) const MAX_LIGHTS: usize = 16;

/// `Light.kind` in the frame block.
pub(crate) const LIGHT_DIRECTIONAL: i32 = 0;
pub(crate) const LIGHT_POINT: i32 = 1;
pub(crate) const LIGHT_SPOT: i32 = 2;

/// Vertex input locations (binding 0, one interleaved `Vertex` per element).
pub(crate) const LOCATION_POSITION: u32 = 0;
pub(crate) const LOCATION_NORMAL: u32 = 1;

/// Descriptor sets: per-frame uniforms and per-material uniforms (binding 0 in each).
pub(crate) const SET_FRAME: u32 = 0;
pub(crate) const SET_MATERIAL: u32 = 1;

/// Specialization constant ids: the light configuration a pipeline is specialized to
/// (src/gpu/pipeline.rs `LightConfig`). SPEC_GENERIC (each constant's default) means "read it from
/// the frame uniforms": the generic pipeline. Light kinds are packed 2 bits a light, light 0 lowest.
pub(crate) const SPEC_ID_LIGHT_COUNT: u32 = 0;
pub(crate) const SPEC_ID_LIGHT_KINDS: u32 = 1;
pub(crate) const SPEC_ID_LOCAL_VIEWER: u32 = 2;
pub(crate) const SPEC_ID_TWO_SIDED: u32 = 3;
pub(crate) const SPEC_GENERIC: i32 = -1;
/// What a pipeline writes (`render --term`): `scene::Term::code`, TERM_FULL the normal render.
pub(crate) const SPEC_ID_TERM: u32 = 4;
pub(crate) const TERM_FULL: i32 = 0;
pub(crate) const TERM_EMISSIVE: i32 = 1;
pub(crate) const TERM_AMBIENT: i32 = 2;
pub(crate) const TERM_DIFFUSE: i32 = 3;
pub(crate) const TERM_SPECULAR: i32 = 4;
pub(crate) const TERM_NORMAL: i32 = 5;
pub(crate) const TERM_N_DOT_L: i32 = 6;
pub(crate) const TERM_DEPTH: i32 = 7;

/// Every constant above, by the name the shaders use.
pub(crate) const MACROS: &[(&str, i64)] = &[
    ("MAX_LIGHTS", MAX_LIGHTS as i64),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL as i64),
    ("LIGHT_POINT", LIGHT_POINT as i64),
    ("LIGHT_SPOT", LIGHT_SPOT as i64),
    ("LOCATION_POSITION", LOCATION_POSITION as i64),
    ("LOCATION_NORMAL", LOCATION_NORMAL as i64),
    ("SET_FRAME", SET_FRAME as i64),
    ("SET_MATERIAL", SET_MATERIAL as i64),
    ("SPEC_ID_LIGHT_COUNT", SPEC_ID_LIGHT_COUNT as i64),
    ("SPEC_ID_LIGHT_KINDS", SPEC_ID_LIGHT_KINDS as i64),
    ("SPEC_ID_LOCAL_VIEWER", SPEC_ID_LOCAL_VIEWER as i64),
    ("SPEC_ID_TWO_SIDED", SPEC_ID_TWO_SIDED as i64),
    ("SPEC_GENERIC", SPEC_GENERIC as i64),
    ("SPEC_ID_TERM", SPEC_ID_TERM as i64),
    ("TERM_FULL", TERM_FULL as i64),
    ("TERM_EMISSIVE", TERM_EMISSIVE as i64),
    ("TERM_AMBIENT", TERM_AMBIENT as i64),
    ("TERM_DIFFUSE", TERM_DIFFUSE as i64),
    ("TERM_SPECULAR", TERM_SPECULAR as i64),
    ("TERM_NORMAL", TERM_NORMAL as i64),
    ("TERM_N_DOT_L", TERM_N_DOT_L as i64),
    ("TERM_DEPTH", TERM_DEPTH as i64),
];

/// The shader programs: (name, macros). Each is compiled as NAME.vert and NAME.frag, and again
/// with UNCLAMPED as NAME_hdr.vert and NAME_hdr.frag (the float-target variants of EXR dumps).
/// `gpu::pipeline::Variant::shader_name` names one of these for every variant it can ask for
/// (a unit test there checks it).
pub(crate) const PROGRAMS: &[(&str, &[&str])] = &[
    ("unlit", &["SHADING_UNLIT"]),
    ("flat", &["SHADING_FLAT"]),
    ("gouraud_perspective", &["SHADING_GOURAUD"]),
    ("gouraud_screen", &["SHADING_GOURAUD", "INTERP_SCREEN"]),
    ("phong_perspective", &["SHADING_PHONG"]),
    ("phong_screen", &["SHADING_PHONG", "INTERP_SCREEN"]),
];
