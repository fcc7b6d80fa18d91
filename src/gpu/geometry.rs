//! The meshes on the device: one vertex buffer and one index buffer holding every distinct mesh
//! of a scene, and where each mesh lies in them. Gouraud, Phong and unlit draw each mesh's own
//! vertices through its indices; flat shading draws a list of corners instead, each carrying its
//! triangle's face normal, since a vertex shared by several triangles would need several normals.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::{Buffer, BufferDesc};
use super::device::Context;
use super::upload::Upload;
use crate::error::{Error, Result};
use crate::scene::{Mesh, Vertex};

/// How one mesh is drawn from the buffers.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Geometry {
    Indexed {
        first_index: u32,
        index_count: u32,
        vertex_offset: i32,
    },
    Corners {
        first_vertex: u32,
        vertex_count: u32,
    },
}

/// Triangles of flat corners generated and staged at a time (bounded memory for any mesh).
const FLAT_CHUNK: usize = 1 << 16;

/// The buffers, released on drop (the renderer waits for frames in flight first).
pub(crate) struct MeshBuffers {
    pub vertices: Buffer,
    /// Null for corner lists.
    pub(crate) indices: Buffer,
    ranges: Vec<(Arc<Mesh>, Geometry)>,
}

impl MeshBuffers {
    /// Where `mesh` lies, if it was uploaded.
    pub(crate) fn find(&self, mesh: &Arc<Mesh>) -> Option<Geometry> {
        self.ranges
            .iter()
            .find(|(m, _)| Arc::ptr_eq(m, mesh))
            .map(|(_, g)| *g)
    }

    /// Name each mesh by `stand_in(mesh)` from now on, where it gives one.
    pub(crate) fn rekey(&mut self, stand_in: &dyn Fn(&Arc<Mesh>) -> Option<Arc<Mesh>>) {
        for (m, _) in &mut self.ranges {
            if let Some(s) = stand_in(m) {
                *m = s;
            }
        }
    }

    /// Lay out `meshes` one after another and upload them, as corner lists when `flat`.
    pub(crate) fn upload(
        ctx: &Arc<Context>,
        pool: vk::CommandPool,
        meshes: &[Arc<Mesh>],
        flat: bool,
    ) -> Result<MeshBuffers> {
        let (ranges, vertices, indices) = layout(meshes, flat)?;
        let stride = size_of::<Vertex>() as u64;
        let vertex_bytes = vertices * stride;
        let b = MeshBuffers {
            vertices: device_buffer(ctx, "vertex buffer", vertex_bytes, VERTEX)?,
            indices: device_buffer(ctx, "index buffer", indices * 4, INDEX)?,
            ranges,
        };
        if vertex_bytes > 0 {
            let mut up = Upload::new(ctx, pool, &b.vertices, vertex_bytes, "vertex upload")?;
            for m in meshes {
                if flat {
                    for first in (0..m.triangle_count()).step_by(FLAT_CHUNK) {
                        let end = m.triangle_count().min(first + FLAT_CHUNK);
                        up.push(bytemuck::cast_slice(&m.flat_corners(first..end)))?;
                    }
                } else {
                    up.push(bytemuck::cast_slice(&m.vertices))?;
                }
            }
            up.finish()?;
        }
        if indices > 0 {
            let mut up = Upload::new(ctx, pool, &b.indices, indices * 4, "index upload")?;
            for m in meshes {
                up.push(bytemuck::cast_slice(&m.triangles))?;
            }
            up.finish()?;
        }
        Ok(b)
    }
}

const VERTEX: vk::BufferUsageFlags = vk::BufferUsageFlags::VERTEX_BUFFER;
const INDEX: vk::BufferUsageFlags = vk::BufferUsageFlags::INDEX_BUFFER;

/// Each mesh's place, and the vertices and indices in all.
#[allow(clippy::type_complexity)]
fn layout(meshes: &[Arc<Mesh>], flat: bool) -> Result<(Vec<(Arc<Mesh>, Geometry)>, u64, u64)> {
    let (mut vertices, mut indices) = (0u64, 0u64);
    let mut ranges = Vec::with_capacity(meshes.len());
    for m in meshes {
        let corners = 3 * m.triangle_count() as u64;
        let g = if flat {
            Geometry::Corners {
                first_vertex: vertices as u32,
                vertex_count: corners as u32,
            }
        } else {
            Geometry::Indexed {
                first_index: indices as u32,
                index_count: corners as u32,
                vertex_offset: vertices as i32,
            }
        };
        if flat {
            vertices += corners;
        } else {
            vertices += m.vertices.len() as u64;
            indices += corners;
        }
        if vertices > i32::MAX as u64 || indices > u32::MAX as u64 {
            return Err(Error::input(format!(
                "the scene's meshes need {vertices} vertices and {indices} indices; litmus draws at most 2^31 and 2^32"
            )));
        }
        ranges.push((m.clone(), g));
    }
    Ok((ranges, vertices, indices))
}

/// A device-local buffer an upload fills (a null one for 0 bytes).
fn device_buffer(
    ctx: &Arc<Context>,
    name: &str,
    size: u64,
    usage: vk::BufferUsageFlags,
) -> Result<Buffer> {
    if size == 0 {
        return Ok(Buffer::null());
    }
    Buffer::new(
        ctx,
        &BufferDesc {
            name,
            size,
            usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        },
    )
}
