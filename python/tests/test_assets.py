"""Model files from Python: a glTF written here, read through the importer
process (shipped in the package), placed in a scene and seen at its place."""
import base64
import json
import math
import struct

import numpy as np

import sensorcl
from conftest import first_frame


def write_quad_gltf(path):
    """A 2 m square in glTF's x-y plane, facing glTF +z (forward), used by two nodes."""
    positions = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    indices = [0, 1, 2, 0, 2, 3]
    data = b"".join(struct.pack("<3f", *p) for p in positions) + struct.pack("<6H", *indices)
    gltf = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(data),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                       "min": [-1, -1, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
        "meshes": [{"name": "panel", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"name": "sign", "mesh": 0}, {"name": "sign_far", "mesh": 0, "translation": [0, 0, -10]}],
        "scenes": [{"nodes": [0, 1]}],
        "scene": 0,
    }
    path.write_text(json.dumps(gltf))


def test_a_gltf_asset_is_seen_where_it_is_placed(tmp_path, devices):
    path = tmp_path / "sign.gltf"
    write_quad_gltf(path)
    asset = sensorcl.import_asset(path, class_ids=[("sign", 5)])
    assert asset.triangle_count == 2
    assert asset.instance_names == ["ROOT/sign", "ROOT/sign_far"]  # Assimp names the glTF scene ROOT
    scene = sensorcl.Scene()
    instances = scene.add_asset(asset, sensorcl.Pose((3, 0, 0)))
    assert len(instances) == 2
    world = sensorcl.World()
    width = height = 33
    camera = sensorcl.depth_camera("depth", world.add_fixed(), width_px=width, height_px=height, hfov_deg=90)
    manager = sensorcl.SensorManager(scene, world, devices)
    manager.add_sensor(camera)
    image = first_frame(manager, camera)["range"][:, :, 0]
    # glTF is Y-up facing +Z: the square stands in SensorCL's y-z plane, 3 m ahead (its
    # copy 10 m behind it along glTF -z, i.e. 10 m further along -x: behind the camera).
    assert image[height // 2, width // 2] == np.float32(3.0)
    f = (width / 2) / math.tan(math.radians(45))
    edge = f * 1.0 / 3.0  # the square's half side, 1 m at 3 m, in pixels from the centre
    assert math.isinf(image[height // 2, int(width / 2 + edge + 2)])
    assert not math.isinf(image[height // 2, int(width / 2 + edge - 2)])
