"""Open a RenderDoc capture with RenderDoc's replay module and print, as JSON, what it holds:
its actions (draws with their index counts, rendering passes, copies), its resources by kind,
the pipeline and descriptor sets bound at the last draw, and the colour target's bytes after
the frame. Used by tests/it/capture.rs: python3 inspect.py FRAME.rdc (Debian: python3-renderdoc,
imported by /usr/bin/python3)."""
import json
import sys

import renderdoc as rd


def walk(actions):
    for a in actions:
        yield a
        yield from walk(a.children)


def uniforms(ctrl):
    """The fragment shader's blocks at the current event as RenderDoc decodes them: each
    scalar or vector member's values, and each array of them element by element (matrices and
    arrays of structs left out), by block and name."""
    ps = ctrl.GetPipelineState()
    stage = rd.ShaderStage.Fragment
    refl = ps.GetShaderReflection(stage)
    blocks = {}
    for i, block in enumerate(refl.constantBlocks):
        b = ps.GetConstantBuffer(stage, i, 0)
        members = ctrl.GetCBufferVariableContents(
            ps.GetGraphicsPipelineObject(), refl.resourceId, stage,
            ps.GetShaderEntryPoint(stage), i, b.resourceId, b.byteOffset, b.byteSize)
        def plain(v):
            return not v.members and v.rows <= 1

        def value(v):
            n = v.columns
            return (list(v.value.f32v[:n]) if v.type == rd.VarType.Float
                    else list(v.value.s32v[:n]))

        values = {}
        for v in members:
            if plain(v):
                values[v.name] = value(v)
            elif v.members and all(plain(m) for m in v.members):
                values[v.name] = [value(m) for m in v.members]
        blocks[block.name] = values
    return blocks


def main(path):
    rd.InitialiseReplay(rd.GlobalEnvironment(), [])
    cap = rd.OpenCaptureFile()
    result = cap.OpenFile(path, "", None)
    if result != rd.ResultCode.Succeeded:
        raise SystemExit(f"{path}: cannot open: {result}")
    status, ctrl = cap.OpenCapture(rd.ReplayOptions(), None)
    if status != rd.ResultCode.Succeeded:
        raise SystemExit(f"{path}: cannot replay: {status}")
    sf = ctrl.GetStructuredFile()
    actions = list(walk(ctrl.GetRootActions()))
    draws = [a for a in actions if a.flags & rd.ActionFlags.Drawcall]
    out = {
        "vulkan": ctrl.GetAPIProperties().pipelineType == rd.GraphicsAPI.Vulkan,
        "draws": [{"name": a.GetName(sf), "indices": a.numIndices} for a in draws],
        "rendering_passes": sum(1 for a in actions if a.GetName(sf).startswith("vkCmdBeginRendering")),
        "copies": [a.GetName(sf) for a in actions if a.flags & rd.ActionFlags.Copy],
        "resources": {},
    }
    for r in ctrl.GetResources():
        # RenderDoc's default names ("Graphics Pipeline 172"), by kind without the id.
        kind = " ".join(w for w in r.name.split(" ") if not w.isdigit())
        out["resources"][kind] = out["resources"].get(kind, 0) + 1
    if draws:
        ctrl.SetFrameEvent(draws[-1].eventId, False)
        vk = ctrl.GetVulkanPipelineState()
        out["last_draw"] = {
            "pipeline_bound": vk.graphics.pipelineResourceId != rd.ResourceId.Null(),
            "descriptor_sets_bound": len(vk.graphics.descriptorSets),
            "vertex_buffers_bound": len(vk.vertexInput.vertexBuffers),
            "index_buffer_bound": vk.inputAssembly.indexBuffer.resourceId != rd.ResourceId.Null(),
            "viewport": [vk.viewportScissor.viewportScissors[0].vp.width,
                         vk.viewportScissor.viewportScissors[0].vp.height],
        }
        out["uniforms"] = uniforms(ctrl)
        # The colour target after the last draw is the frame's image: read it at the same event.
        targets = [t for t in ctrl.GetTextures()
                   if t.format.compType == rd.CompType.UNorm and t.format.compCount == 4]
        if targets:
            t = targets[0]
            data = ctrl.GetTextureData(t.resourceId, rd.Subresource())
            out["color_target"] = {"width": t.width, "height": t.height, "hex": bytes(data).hex()}
    print(json.dumps(out), flush=True)
    ctrl.Shutdown()
    cap.Shutdown()
    rd.ShutdownReplay()


if __name__ == "__main__":
    main(sys.argv[1])
