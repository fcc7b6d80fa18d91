//! Descriptor set layouts, the pipeline layout, and one graphics pipeline per shading variant,
//! created the first time a variant is drawn and reused for every frame after.

use std::collections::BTreeMap;

use ash::vk;

use std::sync::Arc;

use super::device::{COLOR_FORMAT, Context, DEPTH_FORMAT, HDR_COLOR_FORMAT};
use super::function::LightingFunction;
use super::layout::ObjectPush;
use super::owned::Owned;
use crate::error::Result;
use crate::scene::{Interpolation, LightKind, Scene, Shading, Term, Vertex};
use crate::shader_interface::{
    LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, LOCATION_NORMAL, LOCATION_POSITION, MAX_LIGHTS,
    SET_FRAME, SET_MATERIAL, SPEC_ID_LIGHT_COUNT, SPEC_ID_LIGHT_KINDS, SPEC_ID_LOCAL_VIEWER,
    SPEC_ID_TERM, SPEC_ID_TWO_SIDED,
};

// The pipeline layout lists the set layouts in this order.
const _: () = assert!(SET_FRAME == 0 && SET_MATERIAL == 1);

/// The light configuration a pipeline can be specialized to: the shaders' specialization
/// constants (shaders/layout.glsl). The values themselves (colors, positions) stay uniforms, so
/// one specialized pipeline draws every frame of an animation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct LightConfig {
    pub count: u32,
    /// Each light's `kind` (LIGHT_DIRECTIONAL | LIGHT_POINT | LIGHT_SPOT), 2 bits a light.
    pub(crate) kinds: u32,
    pub(crate) local_viewer: bool,
    pub two_sided: bool,
}

const _: () = assert!(
    2 * MAX_LIGHTS <= 32,
    "light kinds are packed 2 bits a light in 32 bits"
);
// `constants` lists the values in id order, 4 bytes each.
const _: () = assert!(
    SPEC_ID_LIGHT_COUNT == 0
        && SPEC_ID_LIGHT_KINDS == 1
        && SPEC_ID_LOCAL_VIEWER == 2
        && SPEC_ID_TWO_SIDED == 3
);

impl LightConfig {
    pub(crate) fn of(scene: &Scene) -> LightConfig {
        let kinds = scene.lights.iter().enumerate().fold(0u32, |acc, (i, l)| {
            let kind = match l.kind {
                LightKind::Directional => LIGHT_DIRECTIONAL,
                LightKind::Point => LIGHT_POINT,
                LightKind::Spot => LIGHT_SPOT,
            };
            acc | (kind as u32) << (2 * i)
        });
        LightConfig {
            count: scene.lights.len() as u32,
            kinds,
            local_viewer: scene.lighting.local_viewer,
            two_sided: scene.lighting.two_sided,
        }
    }

    /// The specialization constants' values, in SPEC_ID order.
    fn constants(self) -> [i32; 4] {
        [
            self.count as i32,
            self.kinds as i32,
            self.local_viewer as i32,
            self.two_sided as i32,
        ]
    }

    /// For names and traces, e.g. "2 lights [directional, spot], local viewer, two-sided".
    pub(crate) fn describe(self) -> String {
        let kinds: Vec<&str> = (0..self.count)
            .map(|i| match ((self.kinds >> (2 * i)) & 3) as i32 {
                LIGHT_DIRECTIONAL => "directional",
                LIGHT_POINT => "point",
                _ => "spot",
            })
            .collect();
        format!(
            "{} light{} [{}]{}{}",
            self.count,
            if self.count == 1 { "" } else { "s" },
            kinds.join(", "),
            if self.local_viewer {
                ", local viewer"
            } else {
                ""
            },
            if self.two_sided { ", two-sided" } else { "" }
        )
    }
}

/// The specialization constants of a light configuration, as both stages receive them.
struct Specialization {
    entries: Vec<vk::SpecializationMapEntry>,
    values: Vec<i32>,
}

impl Specialization {
    /// A variant's constants, as both stages receive them.
    fn new(variant: Variant) -> Specialization {
        let constants = variant.constants();
        let entries = constants
            .iter()
            .enumerate()
            .map(|(k, &(id, _))| {
                vk::SpecializationMapEntry::default()
                    .constant_id(id)
                    .offset(4 * k as u32)
                    .size(4)
            })
            .collect();
        let values = constants.iter().map(|&(_, v)| v).collect();
        Specialization { entries, values }
    }

    fn info(&self) -> vk::SpecializationInfo<'_> {
        vk::SpecializationInfo::default()
            .map_entries(&self.entries)
            .data(bytemuck::cast_slice(&self.values))
    }
}

/// Which shader variant a pipeline runs. Interpolation only matters for gouraud and phong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Variant {
    pub shading: Shading,
    pub interpolation: Interpolation,
    /// Unclamped lighting into a float color target (EXR frame dumps).
    pub hdr: bool,
    /// The light configuration the pipeline is specialized to; None: the generic pipeline, which
    /// reads it from the frame uniforms. Unlit shades nothing, so it is never specialized.
    pub lights: Option<LightConfig>,
    /// What the pipeline writes: the lit color or one term (`render --term`).
    pub term: Term,
}

impl Variant {
    pub(crate) fn new(shading: Shading, interpolation: Interpolation, hdr: bool) -> Variant {
        let interpolation = match shading {
            Shading::Gouraud | Shading::Phong => interpolation,
            Shading::Flat | Shading::Unlit => Interpolation::Perspective,
        };
        Variant {
            shading,
            interpolation,
            hdr,
            lights: None,
            term: Term::Full,
        }
    }

    /// The same variant specialized to `lights` (unlit stays generic: it lights nothing).
    pub(crate) fn specialized(self, lights: LightConfig) -> Variant {
        Variant {
            lights: (self.shading != Shading::Unlit).then_some(lights),
            ..self
        }
    }

    /// The same variant writing `term`.
    pub(crate) fn writing(self, term: Term) -> Variant {
        Variant { term, ..self }
    }

    /// The specialization constants a pipeline of this variant is made with, (id, value) in
    /// id order: the light configuration's when specialized (none: the generic pipeline reads
    /// it from the frame block), and the term. An Amber script attaches the same (src/amber).
    pub(crate) fn constants(self) -> Vec<(u32, i32)> {
        let mut v = Vec::new();
        if let Some(l) = self.lights {
            let ids = [
                SPEC_ID_LIGHT_COUNT,
                SPEC_ID_LIGHT_KINDS,
                SPEC_ID_LOCAL_VIEWER,
                SPEC_ID_TWO_SIDED,
            ];
            v.extend(ids.into_iter().zip(l.constants()));
        }
        v.push((SPEC_ID_TERM, self.term.code()));
        v
    }

    /// For traces and errors: the shader name, the configuration when specialized, the term.
    pub(crate) fn describe(self) -> String {
        let term = match self.term {
            Term::Full => String::new(),
            t => format!(", writing {}", t.name()),
        };
        match self.lights {
            Some(l) => format!(
                "{}, specialized to {}{term}",
                self.shader_name(),
                l.describe()
            ),
            None => format!("{}, generic{term}", self.shader_name()),
        }
    }

    pub(crate) fn color_format(self) -> vk::Format {
        if self.hdr {
            HDR_COLOR_FORMAT
        } else {
            COLOR_FORMAT
        }
    }

    /// Base name of the SPIR-V files build.rs produced for this variant.
    pub(crate) fn shader_name(self) -> String {
        let base = match self.shading {
            Shading::Gouraud | Shading::Phong => {
                format!("{}_{}", self.shading.name(), self.interpolation.name())
            }
            _ => self.shading.name().to_string(),
        };
        if self.hdr {
            format!("{base}_hdr")
        } else {
            base
        }
    }
}

/// The state every pipeline has, whatever the variant: triangle lists, no culling and
/// counter-clockwise front faces (two-sided lighting needs both faces drawn), the depth test
/// LESS against a buffer cleared to 1 (a deliberate bug aside: gpu/mutant.rs). An Amber script
/// of a case says the same (src/amber), where amber's defaults allow it.
pub(crate) const TOPOLOGY: vk::PrimitiveTopology = vk::PrimitiveTopology::TRIANGLE_LIST;
pub(crate) const CULL_MODE: vk::CullModeFlags = vk::CullModeFlags::NONE;
pub(crate) const FRONT_FACE: vk::FrontFace = vk::FrontFace::COUNTER_CLOCKWISE;

/// The vertex buffer's layout: one interleaved `Vertex` per vertex, its two vectors at the
/// shaders' input locations (src/shader_interface.rs).
fn vertex_layout() -> (
    [vk::VertexInputBindingDescription; 1],
    [vk::VertexInputAttributeDescription; 2],
) {
    let bindings = [vk::VertexInputBindingDescription::default()
        .binding(0)
        .stride(size_of::<Vertex>() as u32)
        .input_rate(vk::VertexInputRate::VERTEX)];
    let attribute = |location: u32, offset: usize| {
        vk::VertexInputAttributeDescription::default()
            .location(location)
            .binding(0)
            .format(vk::Format::R32G32B32_SFLOAT)
            .offset(offset as u32)
    };
    let attributes = [
        attribute(LOCATION_POSITION, std::mem::offset_of!(Vertex, position)),
        attribute(LOCATION_NORMAL, std::mem::offset_of!(Vertex, normal)),
    ];
    (bindings, attributes)
}

/// The pipeline layout, its set layouts and the pipelines made so far (per lighting function and
/// variant), released on drop in field order: pipelines, then the layout, then the set layouts.
pub(crate) struct Pipelines {
    /// By the function's id, then the variant.
    pipelines: BTreeMap<String, BTreeMap<Variant, Owned<vk::Pipeline>>>,
    /// The lighting function new pipelines are compiled with.
    function: Arc<LightingFunction>,
    /// The user's function whose pipelines are among them, if any.
    user: Option<String>,
    layout: Owned<vk::PipelineLayout>,
    /// Set 0: the per-frame uniform buffer.
    frame_set_layout: Owned<vk::DescriptorSetLayout>,
    /// Set 1: one material uniform buffer.
    material_set_layout: Owned<vk::DescriptorSetLayout>,
}

fn ubo_set_layout(
    ctx: &Arc<Context>,
    stages: vk::ShaderStageFlags,
    what: &str,
) -> Result<Owned<vk::DescriptorSetLayout>> {
    let bindings = [vk::DescriptorSetLayoutBinding::default()
        .binding(0)
        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
        .descriptor_count(1)
        .stage_flags(stages)];
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    Owned::create(
        ctx,
        "DescriptorSetLayout",
        format!("vkCreateDescriptorSetLayout ({what})"),
        // SAFETY: the create info and everything it points to live until the call returns, and
        // the device outlives the object (its owner holds the Context).
        // SAFETY: the create info's shader modules, layout and state structs live until the call
        // returns; the cache is this device's, used by one thread at a time (the Pipelines'
        // owner).
        |d| unsafe { d.create_descriptor_set_layout(&info, None) },
        || format!("{what}: binding 0 = uniform buffer ({stages:?})"),
        // SAFETY: destroyed when its owner drops, after every frame that used it has completed.
        |d, l| unsafe { d.destroy_descriptor_set_layout(l, None) },
    )
}

impl Pipelines {
    pub(crate) fn new(ctx: &Arc<Context>, function: Arc<LightingFunction>) -> Result<Pipelines> {
        let both = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let frame_set_layout = ubo_set_layout(ctx, both, "frame set")?;
        let material_set_layout = ubo_set_layout(ctx, both, "material set")?;
        // The layouts in set order: SET_FRAME is 0, SET_MATERIAL 1 (asserted above).
        let sets = [frame_set_layout.raw(), material_set_layout.raw()];
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::VERTEX)
            .offset(0)
            .size(size_of::<ObjectPush>() as u32)];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&sets)
            .push_constant_ranges(&push);
        let layout = Owned::create(
            ctx,
            "PipelineLayout",
            "vkCreatePipelineLayout",
            // SAFETY: the set layouts it names are live (held by the same Pipelines) and the push
            // range fits the device's limit.
            // SAFETY: the create info's shader modules, layout and state structs live until the
            // call returns; the cache is this device's, used by one thread at a time (the
            // Pipelines' owner).
            |d| unsafe { d.create_pipeline_layout(&info, None) },
            || {
                format!(
                    "sets [frame, material], push constants {} bytes (vertex)",
                    size_of::<ObjectPush>()
                )
            },
            // SAFETY: destroyed when its owner drops, after every frame that used it has
            // completed.
            |d, l| unsafe { d.destroy_pipeline_layout(l, None) },
        )?;
        Ok(Pipelines {
            pipelines: BTreeMap::new(),
            user: function.is_user().then(|| function.id().to_string()),
            function,
            layout,
            frame_set_layout,
            material_set_layout,
        })
    }

    pub(crate) fn layout(&self) -> vk::PipelineLayout {
        self.layout.raw()
    }

    pub(crate) fn frame_set_layout(&self) -> vk::DescriptorSetLayout {
        self.frame_set_layout.raw()
    }

    pub(crate) fn material_set_layout(&self) -> vk::DescriptorSetLayout {
        self.material_set_layout.raw()
    }

    /// The lighting function new pipelines are compiled with.
    pub(crate) fn function(&self) -> &Arc<LightingFunction> {
        &self.function
    }

    /// Compile later pipelines with `function` (those of others made so far are kept: switching
    /// back costs nothing), but for a user's function another user's replaces (an edit saved in
    /// the viewer), which is not coming back: its pipelines are destroyed (`replaces` says so
    /// first, so the caller can wait for the frames using them).
    pub(crate) fn set_function(&mut self, function: Arc<LightingFunction>) {
        if function.is_user() {
            let id = function.id().to_string();
            if let Some(old) = self.user.replace(id.clone()).filter(|old| *old != id) {
                self.pipelines.remove(&old);
            }
        }
        self.function = function;
    }

    /// Whether `set_function(function)` destroys pipelines: those of another user's function.
    pub(crate) fn replaces(&self, function: &LightingFunction) -> bool {
        function.is_user() && self.user.as_ref().is_some_and(|old| *old != function.id())
    }

    /// The pipeline for a variant, created on first use.
    pub(crate) fn get(&mut self, ctx: &Arc<Context>, variant: Variant) -> Result<vk::Pipeline> {
        let id = self.function.id();
        if let Some(p) = self.pipelines.get(id).and_then(|m| m.get(&variant)) {
            return Ok(p.raw());
        }
        let p = self.create(ctx, variant)?;
        let raw = p.raw();
        self.pipelines
            .entry(id.to_string())
            .or_default()
            .insert(variant, p);
        Ok(raw)
    }

    fn create(&self, ctx: &Arc<Context>, variant: Variant) -> Result<Owned<vk::Pipeline>> {
        let shaders = variant.shader_name();
        let vert = self.function.module(ctx, &format!("{shaders}.vert"))?;
        let frag = self.function.module(ctx, &format!("{shaders}.frag"))?;
        let base = format!("{shaders}{}", self.function.label());
        let result = self.create_with(ctx, vert.raw(), frag.raw(), variant, &base);
        // Modules are only needed while the pipeline is created.
        drop(vert);
        drop(frag);
        result
    }

    fn create_with(
        &self,
        ctx: &Arc<Context>,
        vert: vk::ShaderModule,
        frag: vk::ShaderModule,
        variant: Variant,
        base: &str,
    ) -> Result<Owned<vk::Pipeline>> {
        let color_format = variant.color_format();
        let name = variant.describe().replacen(&variant.shader_name(), base, 1);
        let constants = Specialization::new(variant);
        let specialization = Some(constants.info());
        let stages = [
            (vk::ShaderStageFlags::VERTEX, vert),
            (vk::ShaderStageFlags::FRAGMENT, frag),
        ]
        .map(|(stage, module)| shader_stage(stage, module, specialization.as_ref()));
        let (bindings, attributes) = vertex_layout();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(TOPOLOGY);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        // LITMUS_MISUSE=pipeline: an invalid width the layer reports and drivers ignore.
        let line_width = if super::fault::misuse("pipeline") {
            0.0
        } else {
            1.0
        };
        let mut provoking = vk::PipelineRasterizationProvokingVertexStateCreateInfoEXT::default()
            .provoking_vertex_mode(vk::ProvokingVertexModeEXT::LAST_VERTEX);
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(CULL_MODE)
            .front_face(FRONT_FACE)
            .line_width(line_width);
        if super::mutant::provoking_last() {
            raster = raster.push_next(&mut provoking);
        }
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(super::mutant::depth_compare());
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(false)
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(DEPTH_FORMAT);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(self.layout.raw())
            .push_next(&mut rendering);
        // A user's functions change with every edit: they stay out of the persistent cache.
        let cache = if self.function.is_user() {
            vk::PipelineCache::null()
        } else {
            ctx.pipeline_cache()
        };
        make_pipeline(ctx, &info, &name, color_format, cache)
    }
}

/// One stage's entry point `main` in `module`, with the specialization constants if any.
fn shader_stage<'a>(
    stage: vk::ShaderStageFlags,
    module: vk::ShaderModule,
    specialization: Option<&'a vk::SpecializationInfo<'a>>,
) -> vk::PipelineShaderStageCreateInfo<'a> {
    let s = vk::PipelineShaderStageCreateInfo::default()
        .stage(stage)
        .module(module)
        .name(c"main");
    match specialization {
        Some(info) => s.specialization_info(info),
        None => s,
    }
}

/// The one vkCreateGraphicsPipelines call, owned.
fn make_pipeline(
    ctx: &Arc<Context>,
    info: &vk::GraphicsPipelineCreateInfo,
    name: &str,
    color_format: vk::Format,
    cache: vk::PipelineCache,
) -> Result<Owned<vk::Pipeline>> {
    Owned::create(
        ctx,
        "Pipeline",
        format!("vkCreateGraphicsPipelines ({name})"),
        // SAFETY: the create info's shader modules, layout and state structs live until the call
        // returns; the cache is this device's, used by one thread at a time (the Pipelines'
        // owner).
        |d| unsafe {
            d.create_graphics_pipelines(cache, std::slice::from_ref(info), None)
                .map(|p| p[0])
                .map_err(|(_, e)| e)
        },
        || {
            format!(
                "{name}: color {color_format:?}, depth {DEPTH_FORMAT:?} LESS, cull none, front CCW, dynamic viewport/scissor"
            )
        },
        // SAFETY: destroyed when its owner drops, after every frame that used it has completed.
        |d, p| unsafe { d.destroy_pipeline(p, None) },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every variant a frame can ask for was compiled (src/shader_interface.rs lists the programs).
    #[test]
    fn every_variant_has_its_shaders() {
        let built: Vec<&str> = super::super::shader::variants().collect();
        for shading in Shading::ALL {
            for interpolation in [Interpolation::Perspective, Interpolation::Screen] {
                for hdr in [false, true] {
                    let name = Variant::new(shading, interpolation, hdr).shader_name();
                    for stage in ["vert", "frag"] {
                        let file = format!("{name}.{stage}");
                        assert!(built.contains(&file.as_str()), "{file} was not built");
                    }
                }
            }
        }
        // And nothing is built that no variant uses (the mistakes are compiled at run time).
        assert_eq!(built.len(), crate::shader_interface::PROGRAMS.len() * 4);
    }
}
