"""Replay a litmus capture (capture.rdc) on this machine's Vulkan driver with RenderDoc's Python
module, without litmus: write the colour target after the frame's last draw as replayed.png
and print one pixel of it with its history (which draw wrote it, the depth test's verdict).

    python3 replay.py capture.rdc X Y      (X from the left, Y from the top)

Debian: apt-get install python3-renderdoc, then run it with /usr/bin/python3 (the module is
built for the system's Python). The replayed image is the replaying driver's: on the driver
that made the capture it is device.png; on another it shows what that one draws."""
import json
import struct
import sys
import zlib

import renderdoc as rd


def walk(actions):
    for a in actions:
        yield a
        yield from walk(a.children)


def write_png(path, width, height, rgba):
    """An 8-bit RGBA PNG from tightly packed rows (the standard library has all it needs)."""
    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    stride = width * 4
    raw = b"".join(b"\0" + rgba[y * stride:(y + 1) * stride] for y in range(height))
    png = (b"\x89PNG\r\n\x1a\n"
           + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)


def main(path, pixel):
    rd.InitialiseReplay(rd.GlobalEnvironment(), [])
    cap = rd.OpenCaptureFile()
    if cap.OpenFile(path, "", None) != rd.ResultCode.Succeeded:
        raise SystemExit(f"{path}: RenderDoc cannot open it")
    status, ctrl = cap.OpenCapture(rd.ReplayOptions(), None)
    if status != rd.ResultCode.Succeeded:
        raise SystemExit(f"{path}: RenderDoc cannot replay it here: {status}")
    sf = ctrl.GetStructuredFile()
    actions = list(walk(ctrl.GetRootActions()))
    names = {a.eventId: a.GetName(sf) for a in actions}
    draws = [a for a in actions if a.flags & rd.ActionFlags.Drawcall]
    if not draws:
        raise SystemExit(f"{path}: the frame has no draws")
    # The colour target the last draw writes, as it stands after that draw.
    ctrl.SetFrameEvent(draws[-1].eventId, True)
    target = ctrl.GetPipelineState().GetOutputTargets()[0].resourceId
    tex = next(t for t in ctrl.GetTextures() if t.resourceId == target)
    w, h = tex.width, tex.height
    data = bytes(ctrl.GetTextureData(target, rd.Subresource()))
    write_png("replayed.png", w, h, data)
    out = {"capture": path, "draws": len(draws), "width": w, "height": h,
           "format": tex.format.Name(), "image": "replayed.png"}
    if pixel is not None:
        x, y = pixel
        if not (0 <= x < w and 0 <= y < h):
            raise SystemExit(f"pixel {x},{y} is outside the {w}x{h} target")
        out["pixel"] = {"x": x, "y": y, "rgba8": list(data[(y * w + x) * 4:(y * w + x) * 4 + 4])}
        history = []
        for m in ctrl.PixelHistory(target, x, y, rd.Subresource(), rd.CompType.Typeless):
            c = m.postMod.col.floatValue
            history.append({
                "event": m.eventId,
                "call": names.get(m.eventId, "?"),
                "primitive": m.primitiveID,
                "passed": m.Passed(),
                "depth_test_failed": m.depthTestFailed,
                "after": [round(v * 255) for v in c[:4]],
                "depth_after": m.postMod.depth,
            })
        out["pixel"]["history"] = history
    print(json.dumps(out, indent=1))
    ctrl.Shutdown()
    cap.Shutdown()
    rd.ShutdownReplay()


if __name__ == "__main__":
    if len(sys.argv) not in (2, 4):
        raise SystemExit(__doc__)
    main(sys.argv[1], (int(sys.argv[2]), int(sys.argv[3])) if len(sys.argv) == 4 else None)
