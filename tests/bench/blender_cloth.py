# Blender's cloth simulation on a fitted garment, for the bench's side-by-side with our drape
# (tests/bench/blender_cloth.ts writes the input and reads the output). Run by the bench as
#   blender -b --factory-startup --python tests/bench/blender_cloth.py -- IN.json OUT.bin
# IN.json: {"body": {"positions", "indices"}, "garment": {"positions", "indices"}, "pins": [[vertex, weight]],
#           "fps", "max_frames", "rest_speed_m_s"}
# Prints one line "BLENDER_CLOTH {json}" (frames, at_rest, times) and writes the garment's last
# positions to OUT.bin as little-endian float32, in the input's vertex order.
import json
import struct
import sys
import time

import bpy


def mesh_object(name, positions, indices):
    verts = [tuple(positions[i:i + 3]) for i in range(0, len(positions), 3)]
    faces = [tuple(indices[i:i + 3]) for i in range(0, len(indices), 3)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)   # keeps the vertex order: the output is read back by index
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    with open(args[0]) as f:
        spec = json.load(f)
    scene = bpy.context.scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    fps = int(spec.get("fps", 24))
    max_frames = int(spec.get("max_frames", 240))
    scene.render.fps = fps
    scene.frame_start, scene.frame_end = 1, max_frames + 1
    # Our units are metres, Y up; Blender's gravity is -Z, so gravity is turned to -Y.
    scene.gravity = (0.0, -9.81, 0.0)

    body = mesh_object("body", spec["body"]["positions"], spec["body"]["indices"])
    body.modifiers.new("collision", "COLLISION")
    body.collision.thickness_outer = 0.005
    body.collision.cloth_friction = 5.0

    garment = mesh_object("garment", spec["garment"]["positions"], spec["garment"]["indices"])
    pins = spec.get("pins", [])
    cloth = garment.modifiers.new("cloth", "CLOTH")
    settings = cloth.settings
    settings.quality = 5                      # Blender's default solver steps per frame
    settings.time_scale = 1.0
    if pins:
        group = garment.vertex_groups.new(name="pins")
        for vertex, weight in pins:           # the loading regions' t, as our drape's soft pins
            group.add([int(vertex)], float(weight), "REPLACE")
        settings.vertex_group_mass = "pins"
    collision = cloth.collision_settings
    collision.use_collision = True
    collision.distance_min = 0.005
    collision.use_self_collision = True
    collision.self_distance_min = 0.003
    cloth.point_cache.frame_start, cloth.point_cache.frame_end = 1, max_frames + 1

    n = len(spec["garment"]["positions"]) // 3
    rest_speed = float(spec.get("rest_speed_m_s", 0.01))
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def positions():
        ev = garment.evaluated_get(depsgraph)
        mesh = ev.to_mesh()
        out = [0.0] * (3 * n)
        mesh.vertices.foreach_get("co", out)
        ev.to_mesh_clear()
        return out

    scene.frame_set(1)
    previous = positions()
    frame_ms = []
    at_rest, calm = False, 0
    speed = float("inf")
    t_all = time.perf_counter()
    frames = 0
    for frame in range(2, max_frames + 2):
        t0 = time.perf_counter()
        scene.frame_set(frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        current = positions()
        frame_ms.append(1000 * (time.perf_counter() - t0))
        frames += 1
        step = max(((current[i] - previous[i]) ** 2 + (current[i + 1] - previous[i + 1]) ** 2 +
                    (current[i + 2] - previous[i + 2]) ** 2) ** 0.5 for i in range(0, 3 * n, 3))
        speed = step * fps
        previous = current
        calm = calm + 1 if speed < rest_speed else 0
        if calm >= 3:                         # the rest rule of our drape: 3 calm steps in a row
            at_rest = True
            break
    total_ms = 1000 * (time.perf_counter() - t_all)
    with open(args[1], "wb") as f:
        f.write(struct.pack("<%df" % (3 * n), *previous))
    frame_ms.sort()
    print("BLENDER_CLOTH " + json.dumps({
        "version": bpy.app.version_string, "frames": frames, "at_rest": at_rest, "ms": total_ms,
        "median_frame_ms": frame_ms[len(frame_ms) // 2], "max_frame_ms": frame_ms[-1],
        "residual_speed_m_s": speed, "simulated_s": frames / fps, "pins": len(pins)}))


main()
