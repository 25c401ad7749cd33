# Reads a textured mesh with Open3D and prints, as JSON, what it found: counts, and for every triangle its
# material id, the centroid of its corner UVs and the texel Open3D has there. Used by tests/io/texture_interop_test.cpp.
import json
import sys

import numpy as np
import open3d as o3d

mesh = o3d.io.read_triangle_mesh(sys.argv[1], enable_post_processing=False)
triangles = np.asarray(mesh.triangles)
uvs = np.asarray(mesh.triangle_uvs)
ids = np.asarray(mesh.triangle_material_ids) if mesh.has_triangle_material_ids() else np.zeros(len(triangles), int)
# Open3D lists an empty image for a material without one (its default material, for OBJ), and material ids
# index this list.
images = [None if t.is_empty() else np.asarray(t) for t in mesh.textures]
faces = []
for f in range(len(triangles)):
    u, v = uvs[3 * f:3 * f + 3].mean(axis=0) if len(uvs) == 3 * len(triangles) else (0.0, 0.0)
    texture = int(ids[f]) if len(ids) == len(triangles) else 0
    entry = {"material": texture, "u": float(u), "v": float(v)}
    if 0 <= texture < len(images) and images[texture] is not None:
        image = images[texture]
        h, w = image.shape[0], image.shape[1]
        x = min(int(u * w), w - 1)
        # Open3D's convention (OBJ and glTF alike): v up, and the image flipped on loading so that its first
        # row is v = 0; the texel at (u, v) is then row v * h of the array.
        texel = image[min(int(v * h), h - 1), x]
        entry["texel"] = [int(c) for c in np.atleast_1d(texel)]
    faces.append(entry)
print(json.dumps({"vertices": len(mesh.vertices), "triangles": len(triangles), "corner_uvs": len(uvs),
                  "textures": [[int(i.shape[1]), int(i.shape[0])] for i in images if i is not None], "faces": faces}))
