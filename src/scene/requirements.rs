//! The device requirements a scene's `[expect.requires]` may state, by their Vulkan names:
//! VkPhysicalDeviceFeatures members (true or not) and VkPhysicalDeviceLimits members (scalar
//! integers, each needing at least a value). One table each, read by the scene format (which
//! names exist) and the conformance worker (what the device has).

use ash::vk;

type Feature = fn(&vk::PhysicalDeviceFeatures) -> vk::Bool32;
type Limit = fn(&vk::PhysicalDeviceLimits) -> u32;

macro_rules! table {
    ($names:ident, $table:ident, $ty:ty, $($name:literal => $field:ident),* $(,)?) => {
        /// The names, in the order of the Vulkan spec's structure.
        pub(crate) const $names: &[&str] = &[$($name),*];
        const $table: &[(&str, $ty)] = &[$(($name, |s| s.$field)),*];
    };
}

table!(
    FEATURE_NAMES,
    FEATURES,
    Feature,
    "robustBufferAccess" => robust_buffer_access,
    "fullDrawIndexUint32" => full_draw_index_uint32,
    "imageCubeArray" => image_cube_array,
    "independentBlend" => independent_blend,
    "geometryShader" => geometry_shader,
    "tessellationShader" => tessellation_shader,
    "sampleRateShading" => sample_rate_shading,
    "dualSrcBlend" => dual_src_blend,
    "logicOp" => logic_op,
    "multiDrawIndirect" => multi_draw_indirect,
    "drawIndirectFirstInstance" => draw_indirect_first_instance,
    "depthClamp" => depth_clamp,
    "depthBiasClamp" => depth_bias_clamp,
    "fillModeNonSolid" => fill_mode_non_solid,
    "depthBounds" => depth_bounds,
    "wideLines" => wide_lines,
    "largePoints" => large_points,
    "alphaToOne" => alpha_to_one,
    "multiViewport" => multi_viewport,
    "samplerAnisotropy" => sampler_anisotropy,
    "textureCompressionETC2" => texture_compression_etc2,
    "textureCompressionASTC_LDR" => texture_compression_astc_ldr,
    "textureCompressionBC" => texture_compression_bc,
    "occlusionQueryPrecise" => occlusion_query_precise,
    "pipelineStatisticsQuery" => pipeline_statistics_query,
    "vertexPipelineStoresAndAtomics" => vertex_pipeline_stores_and_atomics,
    "fragmentStoresAndAtomics" => fragment_stores_and_atomics,
    "shaderTessellationAndGeometryPointSize" => shader_tessellation_and_geometry_point_size,
    "shaderImageGatherExtended" => shader_image_gather_extended,
    "shaderStorageImageExtendedFormats" => shader_storage_image_extended_formats,
    "shaderStorageImageMultisample" => shader_storage_image_multisample,
    "shaderStorageImageReadWithoutFormat" => shader_storage_image_read_without_format,
    "shaderStorageImageWriteWithoutFormat" => shader_storage_image_write_without_format,
    "shaderUniformBufferArrayDynamicIndexing" => shader_uniform_buffer_array_dynamic_indexing,
    "shaderSampledImageArrayDynamicIndexing" => shader_sampled_image_array_dynamic_indexing,
    "shaderStorageBufferArrayDynamicIndexing" => shader_storage_buffer_array_dynamic_indexing,
    "shaderStorageImageArrayDynamicIndexing" => shader_storage_image_array_dynamic_indexing,
    "shaderClipDistance" => shader_clip_distance,
    "shaderCullDistance" => shader_cull_distance,
    "shaderFloat64" => shader_float64,
    "shaderInt64" => shader_int64,
    "shaderInt16" => shader_int16,
    "shaderResourceResidency" => shader_resource_residency,
    "shaderResourceMinLod" => shader_resource_min_lod,
    "sparseBinding" => sparse_binding,
    "sparseResidencyBuffer" => sparse_residency_buffer,
    "sparseResidencyImage2D" => sparse_residency_image2_d,
    "sparseResidencyImage3D" => sparse_residency_image3_d,
    "sparseResidency2Samples" => sparse_residency2_samples,
    "sparseResidency4Samples" => sparse_residency4_samples,
    "sparseResidency8Samples" => sparse_residency8_samples,
    "sparseResidency16Samples" => sparse_residency16_samples,
    "sparseResidencyAliased" => sparse_residency_aliased,
    "variableMultisampleRate" => variable_multisample_rate,
    "inheritedQueries" => inherited_queries,
);

table!(
    LIMIT_NAMES,
    LIMITS,
    Limit,
    "maxImageDimension1D" => max_image_dimension1_d,
    "maxImageDimension2D" => max_image_dimension2_d,
    "maxImageDimension3D" => max_image_dimension3_d,
    "maxImageDimensionCube" => max_image_dimension_cube,
    "maxImageArrayLayers" => max_image_array_layers,
    "maxTexelBufferElements" => max_texel_buffer_elements,
    "maxUniformBufferRange" => max_uniform_buffer_range,
    "maxStorageBufferRange" => max_storage_buffer_range,
    "maxPushConstantsSize" => max_push_constants_size,
    "maxMemoryAllocationCount" => max_memory_allocation_count,
    "maxSamplerAllocationCount" => max_sampler_allocation_count,
    "maxBoundDescriptorSets" => max_bound_descriptor_sets,
    "maxPerStageDescriptorSamplers" => max_per_stage_descriptor_samplers,
    "maxPerStageDescriptorUniformBuffers" => max_per_stage_descriptor_uniform_buffers,
    "maxPerStageDescriptorStorageBuffers" => max_per_stage_descriptor_storage_buffers,
    "maxPerStageDescriptorSampledImages" => max_per_stage_descriptor_sampled_images,
    "maxPerStageDescriptorStorageImages" => max_per_stage_descriptor_storage_images,
    "maxPerStageResources" => max_per_stage_resources,
    "maxDescriptorSetSamplers" => max_descriptor_set_samplers,
    "maxDescriptorSetUniformBuffers" => max_descriptor_set_uniform_buffers,
    "maxDescriptorSetStorageBuffers" => max_descriptor_set_storage_buffers,
    "maxVertexInputAttributes" => max_vertex_input_attributes,
    "maxVertexInputBindings" => max_vertex_input_bindings,
    "maxVertexInputAttributeOffset" => max_vertex_input_attribute_offset,
    "maxVertexInputBindingStride" => max_vertex_input_binding_stride,
    "maxVertexOutputComponents" => max_vertex_output_components,
    "maxFragmentInputComponents" => max_fragment_input_components,
    "maxFragmentOutputAttachments" => max_fragment_output_attachments,
    "maxFragmentCombinedOutputResources" => max_fragment_combined_output_resources,
    "maxDrawIndexedIndexValue" => max_draw_indexed_index_value,
    "maxDrawIndirectCount" => max_draw_indirect_count,
    "maxViewports" => max_viewports,
    "subPixelPrecisionBits" => sub_pixel_precision_bits,
    "subTexelPrecisionBits" => sub_texel_precision_bits,
    "mipmapPrecisionBits" => mipmap_precision_bits,
    "viewportSubPixelBits" => viewport_sub_pixel_bits,
    "maxFramebufferWidth" => max_framebuffer_width,
    "maxFramebufferHeight" => max_framebuffer_height,
    "maxFramebufferLayers" => max_framebuffer_layers,
    "maxColorAttachments" => max_color_attachments,
    "maxClipDistances" => max_clip_distances,
    "maxCullDistances" => max_cull_distances,
    "maxCombinedClipAndCullDistances" => max_combined_clip_and_cull_distances,
    "discreteQueuePriorities" => discrete_queue_priorities,
);

/// The accessor of the feature named `name`, if it is one.
pub(crate) fn feature(name: &str) -> Option<Feature> {
    FEATURES.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
}

/// The accessor of the limit named `name`, if it is one.
pub(crate) fn limit(name: &str) -> Option<Limit> {
    LIMITS.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
}

/// Why a device with these features and limits cannot run a case needing `features` and at
/// least `limits`, or None if it can. Names are checked when the scene is read.
pub(crate) fn unmet(
    have: &vk::PhysicalDeviceFeatures,
    limits: &vk::PhysicalDeviceLimits,
    features: &[String],
    needed: &[(String, u32)],
) -> Option<String> {
    let mut why: Vec<String> = features
        .iter()
        .filter(|f| feature(f).is_some_and(|get| get(have) == vk::FALSE))
        .map(|f| format!("needs the feature {f}, which the device lacks"))
        .collect();
    for (name, least) in needed {
        let value = limit(name).map_or(0, |get| get(limits));
        if value < *least {
            why.push(format!("needs {name} >= {least}, the device has {value}"));
        }
    }
    (!why.is_empty()).then(|| why.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_reach_their_members() {
        let f = vk::PhysicalDeviceFeatures {
            depth_bounds: vk::TRUE,
            texture_compression_astc_ldr: vk::TRUE,
            ..Default::default()
        };
        assert_eq!(feature("depthBounds").map(|g| g(&f)), Some(vk::TRUE));
        assert_eq!(
            feature("textureCompressionASTC_LDR").map(|g| g(&f)),
            Some(vk::TRUE)
        );
        assert_eq!(feature("wideLines").map(|g| g(&f)), Some(vk::FALSE));
        assert!(feature("depthbounds").is_none());
        assert_eq!(FEATURE_NAMES.len(), 55);
        let l = vk::PhysicalDeviceLimits {
            max_image_dimension2_d: 4096,
            sub_pixel_precision_bits: 8,
            ..Default::default()
        };
        assert_eq!(limit("maxImageDimension2D").map(|g| g(&l)), Some(4096));
        assert_eq!(limit("subPixelPrecisionBits").map(|g| g(&l)), Some(8));
    }

    #[test]
    fn unmet_requirements_say_which_and_by_how_much() {
        let f = vk::PhysicalDeviceFeatures {
            wide_lines: vk::TRUE,
            ..Default::default()
        };
        let l = vk::PhysicalDeviceLimits {
            max_image_dimension2_d: 4096,
            ..Default::default()
        };
        let wide = vec!["wideLines".to_string()];
        assert_eq!(
            unmet(&f, &l, &wide, &[("maxImageDimension2D".into(), 4096)]),
            None
        );
        assert_eq!(
            unmet(&f, &l, &["depthBounds".into()], &[("maxImageDimension2D".into(), 8192)]),
            Some("needs the feature depthBounds, which the device lacks; needs maxImageDimension2D >= 8192, the device has 4096".into())
        );
    }
}
