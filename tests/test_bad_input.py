"""A catalogue of bad input: each one line on stderr, exit status 2, no traceback, nothing written to --out.

Each case is a command line run as a user runs it (the installed ``hybrid``
script), in a fresh folder that holds the files the case needs.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HYBRID = Path(sys.executable).with_name("hybrid")
GOOD_SCENE = """name = "box"
[camera]
eye = [0, 2, 5]
target = [0, 0, 0]
resolution = [32, 24]
[[mesh]]
shape = "box"
[[light]]
name = "sun"
type = "directional"
direction = [0, -1, 0]
"""

DISK_SCENE = GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "area"\nshape = "disk"\nradius = 0.5\nposition = [0, 3, 0]\nnormal = [0, -1, 0]').replace('name = "sun"', 'name = "disk"')

CASES = {
    # the option parser
    "map size 0": ["analyze", "--shadow-map-size", "0"],
    "unknown option": ["analyze", "--bogus"],
    "extra argument": ["analyze", "pillars", "extra"],
    "seed not a number": ["analyze", "--seed", "abc"],
    "seed negative": ["analyze", "box.toml", "--seed", "-3"],
    "obj face index 0": ["analyze", "zeroface.toml"],
    "regress bound text": ["regress", "boundtext.toml"],
    "regress bound nan": ["regress", "boundnan.toml"],
    "regress reports under a file": ["regress", "boundfail.toml", "--out", "a-file/regress"],
    "sweep seed negative": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--seed", "-1"],
    "sweep scheduler not an address": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--scheduler", "notaurl"],
    "rt_soft rays past any budget": ["analyze", "spheres-under-area-light", "--resolution", "32x24", "-t", "rt_soft", "--set", "rt_soft.rays=100000000"],
    "repeats negative": ["analyze", "--repeats", "-1"],
    "unknown command": ["bogus-command"],
    "regress without baseline": ["regress"],
    # values
    "bias nan": ["analyze", "--set", "shadow_map.slope_bias=nan"],
    "ssao radius inf": ["analyze", "--set", "ssao.radius=inf"],
    "ssao radius zero": ["analyze", "--set", "ssao.radius=0"],
    "unknown technique option": ["analyze", "--set", "shadow_map.colour=1"],
    "setting without value": ["analyze", "--set", "shadow_map.size"],
    "truth tolerance nan": ["analyze", "--truth", "tolerance=nan"],
    "truth option unknown": ["analyze", "--truth", "rays=3"],
    "truth samples not a multiple": ["analyze", "--truth", "samples=10"],
    "resolution malformed": ["analyze", "--resolution", "640by480"],
    "resolution zero": ["analyze", "--resolution", "0x10"],
    "unknown technique": ["analyze", "-t", "raytrace"],
    "technique without its light": ["analyze", "sphere-over-plane", "-t", "pcss"],
    "unknown scene": ["analyze", "no-such-scene"],
    "missing scene file": ["analyze", "missing.toml"],
    "max error nan": ["recommend", "pillars", "--max-error", "nan"],
    "sweep without params": ["sweep", "pillars"],
    "sweep param not typed": ["sweep", "pillars", "--param", "shadow_map.size=1x"],
    "sweep into a file": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "a-file"],
    "analyze into a file": ["analyze", "box.toml", "--out", "a-file"],
    "analyze under a file": ["analyze", "box.toml", "-t", "shadow_map", "--out", "a-file/report"],
    "analyze into /proc": ["analyze", "box.toml", "-t", "shadow_map", "--out", "/proc/hybrid-report"],
    "compare under a file": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--out", "a-file/a/b"],
    "compare into /proc": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--out", "/proc/hybrid-report"],
    "sweep under a file": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "a-file/sweep"],
    "compare without buffers": ["compare", "pillars"],
    "compare unknown light": ["compare", "pillars", "--visibility", "moon=x.npy"],
    "compare missing buffer": ["compare", "pillars", "--visibility", "sun=missing.npy"],
    "compare bad definition": ["compare", "pillars", "--ao", "x.npy", "--ao-definition", "cos"],
    "user shader without header": ["analyze", "box.toml", "-t", "plain.glsl"],
    "user shader binary": ["analyze", "box.toml", "-t", "binary.glsl"],
    "user shader without its entry point": ["analyze", "box.toml", "-t", "noentry.glsl"],
    "scene name escaping": ["analyze", "escape.toml"],
    # scene files
    "scene not toml": ["analyze", "broken.toml"],
    "scene unknown key": ["analyze", "colour.toml"],
    "scene no mesh": ["analyze", "nomesh.toml"],
    "scene missing mesh file": ["analyze", "missingmesh.toml"],
    "scene nan vertex": ["analyze", "nanmesh.toml"],
    "scene vertex past float32": ["analyze", "hugemesh.toml"],
    "scene light type": ["analyze", "lasertype.toml"],
    "scene zero direction": ["analyze", "zerodir.toml"],
    "scene duplicate light names": ["analyze", "twosuns.toml"],
    "scene camera target at eye": ["analyze", "eyetarget.toml"],
    "scene far before near": ["analyze", "farnear.toml"],
    "scene fov 180": ["analyze", "fov.toml"],
    "scene inf translate": ["analyze", "inftranslate.toml"],
    "scene area light zero size": ["analyze", "zeroarea.toml"],
    "scene area light without normal": ["analyze", "nonormal.toml"],
    "scene effects unknown": ["analyze", "effects.toml"],
    "scene truth tolerance zero": ["analyze", "truthzero.toml"],
    "scene not utf8": ["analyze", "latin1.toml"],
    "scene is a folder": ["analyze", "folder.toml"],
    "scene camera inside a box": ["analyze", "inside.toml"],
    "scene resolution huge": ["analyze", "box.toml", "--resolution", "100000x100000"],
    # sweep files
    "sweep file missing": ["sweep", "box.toml", "--file", "nosweep.toml"],
    "sweep file not toml": ["sweep", "box.toml", "--file", "broken.toml"],
    "sweep file unknown key": ["sweep", "box.toml", "--file", "sweepkey.toml"],
    "sweep value not a list": ["sweep", "box.toml", "--file", "sweepcolour.toml"],
    "sweep param not a table": ["sweep", "box.toml", "--file", "sweepscalar.toml"],
    "sweep empty value list": ["sweep", "box.toml", "--file", "sweepempty.toml"],
    "sweep resolution wrong": ["sweep", "box.toml", "--file", "sweepres.toml"],
    "sweep truth not a table": ["sweep", "box.toml", "--file", "sweeptruth.toml"],
    "sweep file is a folder": ["sweep", "box.toml", "--file", "folder.toml"],
    "sweep file not utf8": ["sweep", "box.toml", "--file", "latin1.toml"],
    "sweep param unknown technique": ["sweep", "box.toml", "--param", "raytrace.size=64"],
    "sweep param unknown option": ["sweep", "box.toml", "--param", "shadow_map.colour=1"],
    "sweep param no values": ["sweep", "box.toml", "--param", "shadow_map.size"],
    "sweep workers negative": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--workers", "-1"],
    "sweep truth nan": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--truth", "tolerance=nan"],
    "sweep value refused before the first runs": ["sweep", "box.toml", "--param", "shadow_map.size=64,0"],
    "sweep map past the memory": ["sweep", "box.toml", "--param", "shadow_map.size=64,100000"],
    "sweep metric unknown": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--metric", "misclasified"],
    "sweep past the configuration ceiling": ["sweep", "box.toml", "--param", "shadow_map.size=" + ",".join(str(size) for size in range(1, 1002))],
    # other commands
    "plan unknown technique": ["plan", "pillars", "-t", "raytrace"],
    "plan bad setting": ["plan", "pillars", "--set", "pssm.splits=many"],
    "plan setting for a technique not run": ["plan", "pillars", "-t", "shadow_map", "--set", "pssm.splits=2"],
    "recommend without a sweep": ["recommend", "box.toml"],
    "recommend unknown scene": ["recommend", "nowhere"],
    "export unknown scene": ["export", "nowhere"],
    "export bad resolution": ["export", "pillars", "--resolution", "x"],
    "compare bad name": ["compare", "box.toml", "--visibility", "sun=x.npy", "--name", "a b"],
    "compare wrong size": ["compare", "box.toml", "--visibility", "sun=x.npy"],
    "compare not npy": ["compare", "box.toml", "--visibility", "sun=plain.glsl"],
    "compare bad channel": ["compare", "box.toml", "--visibility", "sun=rgb.npy:7"],
    "compare texels without map": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy"],
    "compare nan buffer": ["compare", "box.toml", "--visibility", "sun=nan.npy"],
    "compare ao of 200": ["compare", "box.toml", "--ao", "ao200.npy"],
    "compare nan shadow-map matrix": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=nanmap.json"],
    "compare singular shadow-map matrix": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=zeromap.json"],
    "compare exr cut short": ["compare", "box.toml", "--visibility", "sun=cut.exr"],
    "regress missing file": ["regress", "nobaseline.toml"],
    "regress not toml": ["regress", "broken.toml"],
    "analyze pssm splits 0": ["analyze", "box.toml", "-t", "pssm", "--set", "pssm.splits=0"],
    "analyze pssm scheme": ["analyze", "box.toml", "-t", "pssm", "--set", "pssm.scheme=cubic"],
    "analyze filter unknown": ["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.filter=gauss"],
    "analyze poisson samples 0": ["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.samples=0"],
    "analyze ssao samples 100": ["analyze", "box.toml", "-t", "ssao", "--set", "ssao.samples=100"],
    "analyze volume mode": ["analyze", "box.toml", "-t", "shadow_volume", "--set", "shadow_volume.mode=sideways"],
    "analyze rt rays 0": ["analyze", "spheres-under-area-light", "-t", "rt_soft", "--set", "rt_soft.rays=0"],
    "analyze df grid 2": ["analyze", "box.toml", "-t", "df_shadow", "--set", "df_shadow.grid=2"],
    "analyze boolean word": ["analyze", "box.toml", "-t", "ssao", "--set", "ssao.blur=maybe"],
    "analyze truth min above max": ["analyze", "box.toml", "--truth", "min_samples=512", "--truth", "max_samples=64"],
    "analyze truth sequence": ["analyze", "box.toml", "--truth", "sequence=halton"],
    "analyze edge width negative": ["analyze", "box.toml", "--edge-width", "-1"],
    # scene variants in sweeps
    "sweep light key unknown": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.size=1"],
    "sweep light value not a number": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.intensity=big"],
    "sweep light value negative": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.intensity=-1"],
    "sweep light missing": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.lamp.intensity=2"],
    "sweep light key of another shape": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.radius=1"],
    "sweep light without key": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun=1"],
    # penumbra probes
    "scene probe light not a disk": ["analyze", "probesun.toml"],
    "scene probe blocker above the light": ["analyze", "probehigh.toml"],
    "scene probe blocker nan": ["analyze", "probenan.toml"],
    "scene probe unknown key": ["analyze", "probekey.toml"],
    "scene probe without a blocker": ["analyze", "probeempty.toml"],
    "scene camera path eye at target": ["analyze", "patheye.toml"],
    "scene camera path looking along up": ["analyze", "pathup.toml"],
    # more option values
    "analyze voxel grid 2": ["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.grid=2"],
    "analyze voxel cones 0": ["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.cones=0"],
    "analyze voxel aperture 90": ["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.aperture=90"],
    "analyze df ao grid 1000": ["analyze", "box.toml", "-t", "df_ao", "--set", "df_ao.grid=1000"],
    "analyze pcss size 0": ["analyze", "spheres-under-area-light", "-t", "pcss", "--set", "pcss.size=0"],
    "analyze rt rays negative": ["analyze", "spheres-under-area-light", "-t", "rt_soft", "--set", "rt_soft.rays=-1"],
    "analyze truth max below replicates": ["analyze", "box.toml", "--truth", "max_samples=8"],
    "analyze truth seed below -1": ["analyze", "box.toml", "--truth", "seed=-5"],
    "analyze truth tolerance above 1": ["analyze", "box.toml", "--truth", "tolerance=2"],
    "analyze repeats not a number": ["analyze", "box.toml", "--repeats", "abc"],
    "recommend max error inf": ["recommend", "box.toml", "--max-error", "inf"],
    "scene spot fov 0": ["analyze", "spotfov.toml"],
    "scene mesh scale zero": ["analyze", "scalezero.toml"],
    "scene resolution negative": ["analyze", "negres.toml"],
    "scene sphere light negative radius": ["analyze", "negsphere.toml"],
    "scene rect tangent along normal": ["analyze", "tangent.toml"],
    "export into a file": ["export", "box.toml", "--out", "a-file"],
}

SCENE_VARIANTS = {
    "broken.toml": "name = [\n",
    "colour.toml": GOOD_SCENE + "colour = 1\n",
    "nomesh.toml": GOOD_SCENE.split("[[mesh]]")[0] + GOOD_SCENE.split('shape = "box"')[1],
    "missingmesh.toml": GOOD_SCENE.replace('shape = "box"', 'file = "nowhere.obj"'),
    "nanmesh.toml": GOOD_SCENE.replace('shape = "box"', 'file = "nan.obj"'),
    "hugemesh.toml": GOOD_SCENE.replace('shape = "box"', 'file = "huge.obj"'),
    "zeroface.toml": GOOD_SCENE.replace('shape = "box"', 'file = "zero.obj"'),
    "boundtext.toml": '[[check]]\nscene = "box.toml"\ntechnique = "shadow_map"\n[check.metrics]\nmisclassified = {max = "0.1"}\n',
    "boundfail.toml": '[[check]]\nscene = "box.toml"\ntechnique = "shadow_map"\n[check.metrics]\nmisclassified = {max = -1}\n',  # fails, so its report is written
    "boundnan.toml": '[[check]]\nscene = "box.toml"\ntechnique = "shadow_map"\n[check.metrics]\nmisclassified = {max = nan}\n',
    "lasertype.toml": GOOD_SCENE.replace('type = "directional"', 'type = "laser"'),
    "zerodir.toml": GOOD_SCENE.replace("direction = [0, -1, 0]", "direction = [0, 0, 0]"),
    "twosuns.toml": GOOD_SCENE + '[[light]]\nname = "sun"\ntype = "directional"\ndirection = [0, -1, 1]\n',
    "eyetarget.toml": GOOD_SCENE.replace("target = [0, 0, 0]", "target = [0, 2, 5]"),
    "farnear.toml": GOOD_SCENE.replace("resolution = [32, 24]", "resolution = [32, 24]\nnear = 10\nfar = 1"),
    "fov.toml": GOOD_SCENE.replace("resolution = [32, 24]", "resolution = [32, 24]\nfov = 180"),
    "inftranslate.toml": GOOD_SCENE.replace('shape = "box"', 'shape = "box"\ntranslate = [inf, 0, 0]'),
    "zeroarea.toml": GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "area"\nshape = "rect"\nsize = [0, 1]\nposition = [0, 3, 0]\nnormal = [0, -1, 0]'),
    "nonormal.toml": GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "area"\nshape = "disk"\nradius = 0.5\nposition = [0, 3, 0]'),
    "effects.toml": GOOD_SCENE.replace('name = "box"', 'name = "box"\neffects = ["caustics"]'),
    "truthzero.toml": GOOD_SCENE + "[truth]\ntolerance = 0\n",
    "inside.toml": GOOD_SCENE.replace("eye = [0, 2, 5]", "eye = [0, 0, 0.1]"),
    "sweepcolour.toml": '[param]\n"shadow_map.size" = [64]\ncolour = 1\n',
    "sweepkey.toml": 'colour = 1\n[param]\n"shadow_map.size" = [64]\n',
    "sweepscalar.toml": "param = 3\n",
    "sweepempty.toml": '[param]\n"shadow_map.size" = []\n',
    "sweepres.toml": 'resolution = [64]\n[param]\n"shadow_map.size" = [64]\n',
    "sweeptruth.toml": 'truth = 0.02\n[param]\n"shadow_map.size" = [64]\n',
    "probesun.toml": GOOD_SCENE + '[[penumbra_probe]]\nlight = "sun"\nblocker = [0, 1, 0]\n',
    "probehigh.toml": DISK_SCENE + '[[penumbra_probe]]\nlight = "disk"\nblocker = [0, 9, 0]\n',
    "probenan.toml": DISK_SCENE + '[[penumbra_probe]]\nlight = "disk"\nblocker = [0, nan, 0]\n',
    "probeempty.toml": DISK_SCENE + '[[penumbra_probe]]\nlight = "disk"\nblocker = [2, 1, 0]\n',  # the box spans -0.5 to 0.5
    "patheye.toml": GOOD_SCENE + '[camera_path]\nkeyframes = [{eye = [0, 2, 5], target = [0, 2, 5]}, {eye = [1, 2, 5], target = [0, 0, 0]}]\n',
    "pathup.toml": GOOD_SCENE + '[camera_path]\nkeyframes = [{eye = [0, 2, 5], target = [0, 0, 0]}, {eye = [0, 5, 0], target = [0, 0, 0]}]\n',
    "probekey.toml": DISK_SCENE + '[[penumbra_probe]]\nlight = "disk"\nblocker = [0, 1, 0]\nradius = 2\n',
    "spotfov.toml": GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "spot"\nposition = [0, 3, 0]\ntarget = [0, 0, 0]\nfov = 0'),
    "scalezero.toml": GOOD_SCENE.replace('shape = "box"', 'file = "nan.obj"\nscale = 0').replace("nan.obj", "tri.obj"),
    "negres.toml": GOOD_SCENE.replace("resolution = [32, 24]", "resolution = [-32, 24]"),
    "negsphere.toml": GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "area"\nshape = "sphere"\nradius = -1\nposition = [0, 3, 0]'),
    "tangent.toml": GOOD_SCENE.replace('type = "directional"\ndirection = [0, -1, 0]', 'type = "area"\nshape = "rect"\nsize = [1, 1]\nposition = [0, 3, 0]\nnormal = [0, -1, 0]\ntangent = [0, 2, 0]'),
}


def _gltf(change):
    """A one-triangle glTF, its buffer a data URI, with ``change(document)`` applied: its text."""
    import base64
    import json
    import struct

    data = struct.pack("<9f3I", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 2)
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}],
        "buffers": [{"byteLength": 48, "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    }  # fmt: skip
    change(document)
    return json.dumps(document)


# glTF and PLY files whose indices or matrices are wrong, and exports into places that cannot take them (issue 29).
CASES.update({
    "gltf vertex index out of range": ["analyze", "vertexindex.gltf"],
    "gltf node index out of range": ["analyze", "nodeindex.gltf"],
    "gltf mesh index out of range": ["analyze", "meshindex.gltf"],
    "gltf accessor index out of range": ["analyze", "accessorindex.gltf"],
    "gltf matrix not finite": ["analyze", "infmatrix.gltf"],
    "gltf matrix singular": ["analyze", "singular.gltf"],
    "ply face index out of range": ["analyze", "plyindex.toml"],
    "export under a file": ["export", "box.toml", "--out", "a-file/export"],
    "export into /proc": ["export", "box.toml", "--out", "/proc/hybrid-export"],
    "export over a folder of the user's files": ["export", "box.toml", "--out", "."],
})  # fmt: skip
SCENE_VARIANTS.update({
    "vertexindex.gltf": _gltf(lambda d: d["accessors"][0].update(count=2)),  # the triangle's index 2 is past 2 vertices
    "nodeindex.gltf": _gltf(lambda d: d["scenes"][0].update(nodes=[4])),
    "meshindex.gltf": _gltf(lambda d: d["nodes"][0].update(mesh=3)),
    "accessorindex.gltf": _gltf(lambda d: d["meshes"][0]["primitives"][0]["attributes"].update(POSITION=7)),
    "infmatrix.gltf": _gltf(lambda d: d["nodes"][0].update(translation=[float("inf"), 0, 0])),
    "singular.gltf": _gltf(lambda d: d["nodes"][0].update(scale=[1, 0, 1])),
    "plyindex.toml": GOOD_SCENE.replace('shape = "box"', 'file = "farindex.ply"'),
    "farindex.ply": "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
})



def _folder(tmp_path):
    (tmp_path / "box.toml").write_text(GOOD_SCENE)
    for name, text in SCENE_VARIANTS.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "latin1.toml").write_bytes(GOOD_SCENE.replace("box", "b\xf6x").encode("latin-1"))
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "huge.obj").write_text("v 0 0 0\nv 1e38 0 0\nv 0 1 0\nf 1 2 3\n")  # finite in float64, past float32's reach
    (tmp_path / "zero.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")  # 0-based: OBJ counts from 1
    (tmp_path / "escape.toml").write_text(GOOD_SCENE.replace('name = "box"', 'name = "../../x"'))
    (tmp_path / "a-file").write_text("not a folder")
    (tmp_path / "plain.glsl").write_text("float f() { return 1.0; }\n")
    (tmp_path / "binary.glsl").write_bytes(b"\xff\xfe\x00// hybrid: shadow\n")
    (tmp_path / "noentry.glsl").write_text("// hybrid: shadow\nfloat f(vec2 t) { return 1.0; }\n")
    import numpy as np

    np.save(tmp_path / "x.npy", np.ones((4, 4)))
    np.save(tmp_path / "fit.npy", np.ones((24, 32)))
    np.save(tmp_path / "rgb.npy", np.ones((24, 32, 3)))
    np.save(tmp_path / "texels.npy", np.ones((24, 32, 2)))
    np.save(tmp_path / "nan.npy", np.full((24, 32), np.nan))
    np.save(tmp_path / "ao200.npy", np.full((24, 32), 200.0))  # an 8-bit AO not divided by 255
    identity = np.eye(4).tolist()
    (tmp_path / "nanmap.json").write_text(json.dumps({"view": [[float("nan")] * 4] + identity[1:], "projection": identity, "size": 64}))
    (tmp_path / "zeromap.json").write_text(json.dumps({"view": identity, "projection": np.zeros((4, 4)).tolist(), "size": 64}))
    from hybrid.report.exr import write_exr

    write_exr(tmp_path / "whole.exr", {"visibility": np.ones((24, 32), dtype=np.float32)}, {})
    (tmp_path / "cut.exr").write_bytes((tmp_path / "whole.exr").read_bytes()[:400])  # a download or copy cut short
    return tmp_path


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, name):
    _assert_refused(_folder(tmp_path), CASES[name])


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
@pytest.mark.parametrize("command", [["analyze", "box.toml", "-t", "shadow_map"], ["compare", "box.toml", "--visibility", "sun=fit.npy"]])
def test_a_read_only_out_is_refused_before_any_work(tmp_path, command):
    folder = _folder(tmp_path)
    (folder / "locked").mkdir(mode=0o555)
    _assert_refused(folder, [*command, "--out", "locked/report"])


def _assert_refused(folder, arguments):
    """``hybrid ARGUMENTS`` run in ``folder``: exit 2, one line, no traceback, nothing new in the folder."""
    before = set(os.listdir(folder))
    done = subprocess.run([str(HYBRID), *arguments], cwd=folder, capture_output=True, text=True, timeout=120, env={**os.environ, "COLUMNS": "200"})
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (done.returncode, done.stderr[-500:])
    assert len(lines) == 1 and lines[0].startswith("hybrid: error: "), done.stderr
    assert "Traceback" not in done.stderr
    assert set(os.listdir(folder)) == before, "a refused command wrote files"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_export_into_a_read_only_folder_is_refused_before_any_work(tmp_path):
    folder = _folder(tmp_path)
    (folder / "locked").mkdir(mode=0o555)
    _assert_refused(folder, ["export", "box.toml", "--out", "locked/export"])
