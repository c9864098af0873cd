"""A catalogue of bad input over every command: each one line on stderr naming the input, exit 2, no traceback, nothing written.

Each case is a command line run as a user runs it (the installed ``hybrid``
script, or ``python -m hybrid``), in a fresh folder that holds the files the
case needs and takes whatever it writes, with a temp folder of its own:
after a refusal both are as they were.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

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
    "map size 0": (["analyze", "--shadow-map-size", "0"], "--shadow-map-size"),
    "unknown option": (["analyze", "--bogus"], "--bogus"),
    "extra argument": (["analyze", "pillars", "extra"], "extra"),
    "seed not a number": (["analyze", "--seed", "abc"], "--seed"),
    "seed negative": (["analyze", "box.toml", "--seed", "-3"], "--seed"),
    "obj face index 0": (["analyze", "zeroface.toml"], "zeroface.toml"),
    "regress bound text": (["regress", "boundtext.toml"], "boundtext.toml"),
    "regress bound nan": (["regress", "boundnan.toml"], "boundnan.toml"),
    "regress reports under a file": (["regress", "boundfail.toml", "--out", "a-file/regress"], "--out"),
    "sweep seed negative": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--seed", "-1"], "--seed"),
    "sweep scheduler not an address": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--scheduler", "notaurl"], "--scheduler"),
    "rt_soft rays past any budget": (["analyze", "spheres-under-area-light", "--resolution", "32x24", "-t", "rt_soft", "--set", "rt_soft.rays=100000000"], "rt_soft: rays"),
    "repeats negative": (["analyze", "--repeats", "-1"], "--repeats"),
    "unknown command": (["bogus-command"], "bogus-command"),
    "regress without baseline": (["regress"], "baseline"),
    # values
    "bias nan": (["analyze", "--set", "shadow_map.slope_bias=nan"], "--set"),
    "ssao radius inf": (["analyze", "--set", "ssao.radius=inf"], "--set"),
    "ssao radius zero": (["analyze", "--set", "ssao.radius=0"], "ssao: radius"),
    "unknown technique option": (["analyze", "--set", "shadow_map.colour=1"], "--set"),
    "setting without value": (["analyze", "--set", "shadow_map.size"], "--set"),
    "truth tolerance nan": (["analyze", "--truth", "tolerance=nan"], "--truth"),
    "truth option unknown": (["analyze", "--truth", "rays=3"], "--truth"),
    "truth samples not a multiple": (["analyze", "--truth", "samples=10"], "--truth"),
    "resolution malformed": (["analyze", "--resolution", "640by480"], "--resolution"),
    "resolution zero": (["analyze", "--resolution", "0x10"], "--resolution"),
    "unknown technique": (["analyze", "-t", "raytrace"], "raytrace"),
    "technique without its light": (["analyze", "sphere-over-plane", "-t", "pcss"], "pcss"),
    "unknown scene": (["analyze", "no-such-scene"], "no-such-scene"),
    "missing scene file": (["analyze", "missing.toml"], "missing.toml"),
    "max error nan": (["recommend", "pillars", "--max-error", "nan"], "--max-error"),
    "sweep without params": (["sweep", "pillars"], "--param"),
    "sweep param not typed": (["sweep", "pillars", "--param", "shadow_map.size=1x"], "--param"),
    "sweep into a file": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "a-file"], "--out"),
    "analyze into a file": (["analyze", "box.toml", "--out", "a-file"], "--out"),
    "analyze under a file": (["analyze", "box.toml", "-t", "shadow_map", "--out", "a-file/report"], "--out"),
    "analyze into /proc": (["analyze", "box.toml", "-t", "shadow_map", "--out", "/proc/hybrid-report"], "--out"),
    "compare under a file": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--out", "a-file/a/b"], "--out"),
    "compare into /proc": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--out", "/proc/hybrid-report"], "--out"),
    "sweep under a file": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "a-file/sweep"], "--out"),
    "compare without buffers": (["compare", "pillars"], "--visibility"),
    "compare unknown light": (["compare", "pillars", "--visibility", "moon=x.npy"], "--visibility"),
    "compare missing buffer": (["compare", "pillars", "--visibility", "sun=missing.npy"], "missing.npy"),
    "compare bad definition": (["compare", "box.toml", "--ao", "fit.npy", "--ao-definition", "cos"], "--ao-definition"),
    "user shader without header": (["analyze", "box.toml", "-t", "plain.glsl"], "plain.glsl"),
    "user shader binary": (["analyze", "box.toml", "-t", "binary.glsl"], "binary.glsl"),
    "user shader without its entry point": (["analyze", "box.toml", "-t", "noentry.glsl"], "noentry.glsl"),
    "scene name escaping": (["analyze", "escape.toml"], "escape.toml"),
    # scene files
    "scene not toml": (["analyze", "broken.toml"], "broken.toml"),
    "scene unknown key": (["analyze", "colour.toml"], "colour.toml"),
    "scene no mesh": (["analyze", "nomesh.toml"], "nomesh.toml"),
    "scene missing mesh file": (["analyze", "missingmesh.toml"], "missingmesh.toml"),
    "scene nan vertex": (["analyze", "nanmesh.toml"], "nanmesh.toml"),
    "scene vertex past float32": (["analyze", "hugemesh.toml"], "hugemesh.toml"),
    "scene light type": (["analyze", "lasertype.toml"], "lasertype.toml"),
    "scene zero direction": (["analyze", "zerodir.toml"], "zerodir.toml"),
    "scene duplicate light names": (["analyze", "twosuns.toml"], "twosuns.toml"),
    "scene camera target at eye": (["analyze", "eyetarget.toml"], "eyetarget.toml"),
    "scene far before near": (["analyze", "farnear.toml"], "farnear.toml"),
    "scene fov 180": (["analyze", "fov.toml"], "fov.toml"),
    "scene inf translate": (["analyze", "inftranslate.toml"], "inftranslate.toml"),
    "scene area light zero size": (["analyze", "zeroarea.toml"], "zeroarea.toml"),
    "scene area light without normal": (["analyze", "nonormal.toml"], "nonormal.toml"),
    "scene effects unknown": (["analyze", "effects.toml"], "effects.toml"),
    "scene truth tolerance zero": (["analyze", "truthzero.toml"], "truthzero.toml"),
    "scene not utf8": (["analyze", "latin1.toml"], "latin1.toml"),
    "scene is a folder": (["analyze", "folder.toml"], "folder.toml"),
    "scene camera inside a box": (["analyze", "inside.toml"], "inside.toml"),
    "scene resolution huge": (["analyze", "box.toml", "--resolution", "100000x100000"], "--resolution"),
    # sweep files
    "sweep file missing": (["sweep", "box.toml", "--file", "nosweep.toml"], "nosweep.toml"),
    "sweep file not toml": (["sweep", "box.toml", "--file", "broken.toml"], "broken.toml"),
    "sweep file unknown key": (["sweep", "box.toml", "--file", "sweepkey.toml"], "sweepkey.toml"),
    "sweep value not a list": (["sweep", "box.toml", "--file", "sweepcolour.toml"], "sweepcolour.toml"),
    "sweep param not a table": (["sweep", "box.toml", "--file", "sweepscalar.toml"], "sweepscalar.toml"),
    "sweep empty value list": (["sweep", "box.toml", "--file", "sweepempty.toml"], "sweepempty.toml"),
    "sweep resolution wrong": (["sweep", "box.toml", "--file", "sweepres.toml"], "sweepres.toml"),
    "sweep truth not a table": (["sweep", "box.toml", "--file", "sweeptruth.toml"], "sweeptruth.toml"),
    "sweep file is a folder": (["sweep", "box.toml", "--file", "folder.toml"], "folder.toml"),
    "sweep file not utf8": (["sweep", "box.toml", "--file", "latin1.toml"], "latin1.toml"),
    "sweep param unknown technique": (["sweep", "box.toml", "--param", "raytrace.size=64"], "--param"),
    "sweep param unknown option": (["sweep", "box.toml", "--param", "shadow_map.colour=1"], "--param"),
    "sweep param no values": (["sweep", "box.toml", "--param", "shadow_map.size"], "--param"),
    "sweep workers negative": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--workers", "-1"], "--workers"),
    "sweep truth nan": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--truth", "tolerance=nan"], "--truth"),
    "sweep value refused before the first runs": (["sweep", "box.toml", "--param", "shadow_map.size=64,0"], "--param"),
    "sweep map past the memory": (["sweep", "box.toml", "--param", "shadow_map.size=64,100000"], "--param"),
    "sweep metric unknown": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--metric", "misclasified"], "--metric"),
    "sweep past the configuration ceiling": (["sweep", "box.toml", "--param", "shadow_map.size=" + ",".join(str(size) for size in range(1, 1002))], "--param"),
    # other commands
    "plan unknown technique": (["plan", "pillars", "-t", "raytrace"], "raytrace"),
    "plan bad setting": (["plan", "pillars", "--set", "pssm.splits=many"], "--set"),
    "plan setting for a technique not run": (["plan", "pillars", "-t", "shadow_map", "--set", "pssm.splits=2"], "--set"),
    "recommend without a sweep": (["recommend", "box.toml"], "box.toml"),
    "recommend unknown scene": (["recommend", "nowhere"], "nowhere"),
    "export unknown scene": (["export", "nowhere"], "nowhere"),
    "export bad resolution": (["export", "pillars", "--resolution", "x"], "--resolution"),
    "compare bad name": (["compare", "box.toml", "--visibility", "sun=x.npy", "--name", "a b"], "--name"),
    "compare wrong size": (["compare", "box.toml", "--visibility", "sun=x.npy"], "x.npy"),
    "compare not npy": (["compare", "box.toml", "--visibility", "sun=plain.glsl"], "plain.glsl"),
    "compare bad channel": (["compare", "box.toml", "--visibility", "sun=rgb.npy:7"], "rgb.npy:7"),
    "compare texels without map": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy"], "--texels"),
    "compare nan buffer": (["compare", "box.toml", "--visibility", "sun=nan.npy"], "nan.npy"),
    "compare ao of 200": (["compare", "box.toml", "--ao", "ao200.npy"], "ao200.npy"),
    "compare nan shadow-map matrix": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=nanmap.json"], "nanmap.json"),
    "compare singular shadow-map matrix": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=zeromap.json"], "zeromap.json"),
    "compare exr cut short": (["compare", "box.toml", "--visibility", "sun=cut.exr"], "cut.exr"),
    "regress missing file": (["regress", "nobaseline.toml"], "nobaseline.toml"),
    "regress not toml": (["regress", "broken.toml"], "broken.toml"),
    "analyze pssm splits 0": (["analyze", "box.toml", "-t", "pssm", "--set", "pssm.splits=0"], "pssm: splits"),
    "analyze pssm scheme": (["analyze", "box.toml", "-t", "pssm", "--set", "pssm.scheme=cubic"], "pssm: scheme"),
    "analyze filter unknown": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.filter=gauss"], "shadow_map: filter"),
    "analyze poisson samples 0": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.samples=0"], "samples"),
    "analyze ssao samples 100": (["analyze", "box.toml", "-t", "ssao", "--set", "ssao.samples=100"], "ssao: samples"),
    "analyze volume mode": (["analyze", "box.toml", "-t", "shadow_volume", "--set", "shadow_volume.mode=sideways"], "shadow_volume: mode"),
    "analyze rt rays 0": (["analyze", "spheres-under-area-light", "-t", "rt_soft", "--set", "rt_soft.rays=0"], "rt_soft: rays"),
    "analyze df grid 2": (["analyze", "box.toml", "-t", "df_shadow", "--set", "df_shadow.grid=2"], "df_shadow: grid"),
    "analyze boolean word": (["analyze", "box.toml", "-t", "ssao", "--set", "ssao.blur=maybe"], "--set"),
    "analyze truth min above max": (["analyze", "box.toml", "--truth", "min_samples=512", "--truth", "max_samples=64"], "--truth"),
    "analyze truth sequence": (["analyze", "box.toml", "--truth", "sequence=halton"], "--truth"),
    "analyze edge width negative": (["analyze", "box.toml", "--edge-width", "-1"], "--edge-width"),
    # scene variants in sweeps
    "sweep light key unknown": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.size=1"], "light.sun.size=1"),
    "sweep light value not a number": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.intensity=big"], "light.sun.intensity=big"),
    "sweep light value negative": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.intensity=-1"], "light.sun.intensity=-1"),
    "sweep light missing": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.lamp.intensity=2"], "light.lamp"),
    "sweep light key of another shape": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun.radius=1"], "light.sun.radius"),
    "sweep light without key": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--param", "light.sun=1"], "light.sun=1"),
    # penumbra probes
    "scene probe light not a disk": (["analyze", "probesun.toml"], "probesun.toml"),
    "scene probe blocker above the light": (["analyze", "probehigh.toml"], "probehigh.toml"),
    "scene probe blocker nan": (["analyze", "probenan.toml"], "probenan.toml"),
    "scene probe unknown key": (["analyze", "probekey.toml"], "probekey.toml"),
    "scene probe without a blocker": (["analyze", "probeempty.toml"], "probeempty.toml"),
    "scene camera path eye at target": (["analyze", "patheye.toml"], "patheye.toml"),
    "scene camera path looking along up": (["analyze", "pathup.toml"], "pathup.toml"),
    # more option values
    "analyze voxel grid 2": (["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.grid=2"], "voxel_ao: grid"),
    "analyze voxel cones 0": (["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.cones=0"], "cones"),
    "analyze voxel aperture 90": (["analyze", "box.toml", "-t", "voxel_ao", "--set", "voxel_ao.aperture=90"], "aperture"),
    "analyze df ao grid 1000": (["analyze", "box.toml", "-t", "df_ao", "--set", "df_ao.grid=1000"], "df_ao: grid"),
    "analyze pcss size 0": (["analyze", "spheres-under-area-light", "-t", "pcss", "--set", "pcss.size=0"], "pcss: size"),
    "analyze rt rays negative": (["analyze", "spheres-under-area-light", "-t", "rt_soft", "--set", "rt_soft.rays=-1"], "rt_soft: rays"),
    "analyze truth max below replicates": (["analyze", "box.toml", "--truth", "max_samples=8"], "--truth"),
    "analyze truth seed below -1": (["analyze", "box.toml", "--truth", "seed=-5"], "--truth"),
    "analyze truth tolerance above 1": (["analyze", "box.toml", "--truth", "tolerance=2"], "--truth"),
    "analyze repeats not a number": (["analyze", "box.toml", "--repeats", "abc"], "--repeats"),
    "recommend max error inf": (["recommend", "box.toml", "--max-error", "inf"], "--max-error"),
    "scene spot fov 0": (["analyze", "spotfov.toml"], "spotfov.toml"),
    "scene mesh scale zero": (["analyze", "scalezero.toml"], "scalezero.toml"),
    "scene resolution negative": (["analyze", "negres.toml"], "negres.toml"),
    "scene sphere light negative radius": (["analyze", "negsphere.toml"], "negsphere.toml"),
    "scene rect tangent along normal": (["analyze", "tangent.toml"], "tangent.toml"),
    "export into a file": (["export", "box.toml", "--out", "a-file"], "--out"),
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
    "gltf vertex index out of range": (["analyze", "vertexindex.gltf"], "vertexindex.gltf"),
    "gltf node index out of range": (["analyze", "nodeindex.gltf"], "nodeindex.gltf"),
    "gltf mesh index out of range": (["analyze", "meshindex.gltf"], "meshindex.gltf"),
    "gltf accessor index out of range": (["analyze", "accessorindex.gltf"], "accessorindex.gltf"),
    "gltf matrix not finite": (["analyze", "infmatrix.gltf"], "infmatrix.gltf"),
    "gltf matrix singular": (["analyze", "singular.gltf"], "singular.gltf"),
    "ply face index out of range": (["analyze", "plyindex.toml"], "plyindex.toml"),
    "export under a file": (["export", "box.toml", "--out", "a-file/export"], "--out"),
    "export into /proc": (["export", "box.toml", "--out", "/proc/hybrid-export"], "--out"),
    "export over a folder of the user's files": (["export", "box.toml", "--out", "."], "--out"),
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


TEXELS = ["--visibility", "sun=fit.npy", "--shadow-map", "sun=map.json"]  # what texel coordinates need beside them

# Every file an option names, every number, every output place, over every command (issue 29): unreadable files are
# links to /proc/self/mem, which no one can read from its start (EIO), root included.
CASES.update({
    # scene files and what they name
    "scene file empty": (["analyze", "empty.toml"], "empty.toml"),
    "scene file cut short": (["analyze", "cut.toml"], "cut.toml"),
    "scene file unreadable": (["analyze", "unreadable.toml"], "unreadable.toml"),
    "scene of the wrong kind": (["analyze", "fit.npy"], "fit.npy"),
    "gltf not json": (["analyze", "plain.gltf"], "plain.gltf"),
    "gltf missing": (["analyze", "missing.gltf"], "missing.gltf"),
    "gltf unreadable": (["analyze", "unreadable.gltf"], "unreadable.gltf"),
    "glb cut short": (["analyze", "cut.glb"], "cut.glb"),
    "glb is a folder": (["analyze", "folder.glb"], "folder.glb"),
    "mesh file is a folder": (["analyze", "meshfolder.toml"], "meshfolder.toml"),
    "mesh file of the wrong kind": (["analyze", "meshkind.toml"], "meshkind.toml"),
    "mesh file cut short": (["analyze", "meshcut.toml"], "meshcut.toml"),
    "mesh file empty": (["analyze", "meshempty.toml"], "meshempty.toml"),
    "mesh file unreadable": (["analyze", "meshunreadable.toml"], "meshunreadable.toml"),
    "user shader missing": (["analyze", "box.toml", "-t", "missing.glsl"], "missing.glsl"),
    "user shader a folder": (["analyze", "box.toml", "-t", "folder.glsl"], "folder.glsl"),
    "user shader empty": (["analyze", "box.toml", "-t", "empty.glsl"], "empty.glsl"),
    "user shader cut short": (["analyze", "box.toml", "-t", "cut.glsl", "-q"], "cut.glsl"),  # found by the compiler, after progress lines
    "user shader unreadable": (["analyze", "box.toml", "-t", "unreadable.glsl"], "unreadable.glsl"),
    # analyze's numbers
    "resolution negative": (["analyze", "box.toml", "--resolution", "-32x24"], "--resolution"),
    "resolution nan": (["analyze", "box.toml", "--resolution", "nanx24"], "--resolution"),
    "resolution inf": (["analyze", "box.toml", "--resolution", "32xinf"], "--resolution"),
    "map size negative": (["analyze", "box.toml", "--shadow-map-size", "-64"], "--shadow-map-size"),
    "map size nan": (["analyze", "box.toml", "--shadow-map-size", "nan"], "--shadow-map-size"),
    "map size past the memory": (["analyze", "box.toml", "-t", "shadow_map", "--shadow-map-size", "100000"], "--shadow-map-size"),
    "edge width nan": (["analyze", "box.toml", "--edge-width", "nan"], "--edge-width"),
    "seed nan": (["analyze", "box.toml", "--seed", "nan"], "--seed"),
    "repeats nan": (["analyze", "box.toml", "--repeats", "nan"], "--repeats"),
    "set map size negative": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.size=-1"], "shadow_map: size"),
    "set map size nan": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.size=nan"], "--set"),
    "set map size past the memory": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.size=100000"], "shadow maps 100000x100000"),
    "set bias inf": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.constant_bias=inf"], "--set"),
    "set bias negative inf": (["analyze", "box.toml", "-t", "shadow_map", "--set", "shadow_map.normal_offset=-inf"], "--set"),
    "set pssm splits huge": (["analyze", "box.toml", "-t", "pssm", "--set", "pssm.splits=1000"], "pssm: splits"),
    "set pssm splits negative": (["analyze", "box.toml", "-t", "pssm", "--set", "pssm.splits=-2"], "pssm: splits"),
    "set deep layers zero": (["analyze", "box.toml", "-t", "deep_shadow_map", "--set", "deep_shadow_map.layers=0"], "layers"),
    "set deep layers huge": (["analyze", "box.toml", "-t", "deep_shadow_map", "--set", "deep_shadow_map.layers=100000"], "layers"),
    "set ssao radius negative": (["analyze", "box.toml", "-t", "ssao", "--set", "ssao.radius=-1"], "ssao: radius"),
    "set hbao radius nan": (["analyze", "box.toml", "-t", "hbao", "--set", "hbao.radius=nan"], "--set"),
    "set rt rays nan": (["analyze", "spheres-under-area-light", "-t", "rt_soft", "--set", "rt_soft.rays=nan"], "--set"),
    "truth tolerance negative": (["analyze", "box.toml", "--truth", "tolerance=-0.1"], "--truth"),
    "truth tolerance inf": (["analyze", "box.toml", "--truth", "tolerance=inf"], "--truth"),
    "truth max samples huge": (["analyze", "box.toml", "--truth", "max_samples=10000000000"], "--truth"),
    "truth max samples nan": (["analyze", "box.toml", "--truth", "max_samples=nan"], "--truth"),
    "truth min samples negative": (["analyze", "box.toml", "--truth", "min_samples=-16"], "--truth"),
    "truth samples negative": (["analyze", "box.toml", "--truth", "samples=-16"], "--truth"),
    # compare's files and numbers
    "compare buffer is a folder": (["compare", "box.toml", "--visibility", "sun=folder.npy"], "folder.npy"),
    "compare buffer cut short": (["compare", "box.toml", "--visibility", "sun=cut.npy"], "cut.npy"),
    "compare buffer unreadable": (["compare", "box.toml", "--visibility", "sun=unreadable.npy"], "unreadable.npy"),
    "compare buffer of strings": (["compare", "box.toml", "--visibility", "sun=strings.npy"], "strings.npy"),
    "compare buffer complex": (["compare", "box.toml", "--visibility", "sun=complex.npy"], "complex.npy"),
    "compare buffer negative": (["compare", "box.toml", "--visibility", "sun=negative.npy"], "negative.npy"),
    "compare buffer inf": (["compare", "box.toml", "--visibility", "sun=inf.npy"], "inf.npy"),
    "compare buffer of 255": (["compare", "box.toml", "--visibility", "sun=vis255.npy"], "vis255.npy"),
    "compare channel of a one-channel buffer": (["compare", "box.toml", "--visibility", "sun=fit.npy:2"], "fit.npy:2"),
    "compare png cut short": (["compare", "box.toml", "--visibility", "sun=cut.png"], "cut.png"),
    "compare png of text": (["compare", "box.toml", "--visibility", "sun=text.png"], "text.png"),
    "compare png unreadable": (["compare", "box.toml", "--visibility", "sun=unreadable.png"], "unreadable.png"),
    "compare exr of text": (["compare", "box.toml", "--visibility", "sun=text.exr"], "text.exr"),
    "compare exr unreadable": (["compare", "box.toml", "--visibility", "sun=unreadable.exr"], "unreadable.exr"),
    "compare ao missing": (["compare", "box.toml", "--ao", "missing.npy"], "missing.npy"),
    "compare ao cut short": (["compare", "box.toml", "--ao", "cut.npy"], "cut.npy"),
    "compare ao definition radius zero": (["compare", "box.toml", "--ao", "fit.npy", "--ao-definition", "cosine,none,0"], "--ao-definition"),
    "compare ao definition radius negative": (["compare", "box.toml", "--ao", "fit.npy", "--ao-definition", "cosine,linear,-1"], "--ao-definition"),
    "compare ao definition radius nan": (["compare", "box.toml", "--ao", "fit.npy", "--ao-definition", "cosine,none,nan"], "--ao-definition"),
    "compare ao definition falloff to an infinite radius": (["compare", "box.toml", "--ao", "fit.npy", "--ao-definition", "cosine,linear,inf"], "--ao-definition"),
    "compare texels missing": (["compare", "box.toml", *TEXELS, "--texels", "sun=missing.npy"], "missing.npy"),
    "compare texels cut short": (["compare", "box.toml", *TEXELS, "--texels", "sun=cut.npy"], "cut.npy"),
    "compare texels of strings": (["compare", "box.toml", *TEXELS, "--texels", "sun=strings3.npy"], "strings3.npy"),
    "compare texels nan": (["compare", "box.toml", *TEXELS, "--texels", "sun=nantexels.npy"], "nantexels.npy"),
    "compare texels unreadable": (["compare", "box.toml", *TEXELS, "--texels", "sun=unreadable.npy"], "unreadable.npy"),
    "compare texels of one plane": (["compare", "box.toml", *TEXELS, "--texels", "sun=fit.npy"], "fit.npy"),
    "compare shadow-map missing": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=missing.json"], "missing.json"),
    "compare shadow-map a folder": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=folder.json"], "folder.json"),
    "compare shadow-map cut short": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=cutmap.json"], "cutmap.json"),
    "compare shadow-map unreadable": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=unreadable.json"], "unreadable.json"),
    "compare shadow-map size zero": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=sizezero.json"], "sizezero.json"),
    "compare shadow-map size nan": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=sizenan.json"], "sizenan.json"),
    "compare shadow-map not an object": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--texels", "sun=texels.npy", "--shadow-map", "sun=list.json"], "list.json"),
    "compare name empty": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--name", ""], "--name"),
    "compare visibility without a file": (["compare", "box.toml", "--visibility", "sun="], "--visibility"),
    "compare seed negative": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--seed", "-1"], "--seed"),
    "compare resolution zero": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--resolution", "0x0"], "--resolution"),
    "compare into a file": (["compare", "box.toml", "--visibility", "sun=fit.npy", "--out", "a-file"], "--out"),
    # export
    "export missing scene file": (["export", "missing.toml"], "missing.toml"),
    "export scene not toml": (["export", "broken.toml"], "broken.toml"),
    "export resolution zero": (["export", "box.toml", "--resolution", "0x0"], "--resolution"),
    "export resolution huge": (["export", "box.toml", "--resolution", "100000x100000"], "--resolution"),
    "export unknown option": (["export", "box.toml", "--bogus"], "--bogus"),
    # sweep
    "sweep param nan": (["sweep", "box.toml", "--param", "shadow_map.size=nan"], "--param"),
    "sweep param negative": (["sweep", "box.toml", "--param", "shadow_map.size=64,-1"], "--param"),
    "sweep param bias inf": (["sweep", "box.toml", "--param", "shadow_map.constant_bias=0,inf"], "--param"),
    "sweep light radius zero": (["sweep", "disk.toml", "--param", "light.disk.radius=0"], "light.disk.radius"),
    "sweep light radius nan": (["sweep", "disk.toml", "--param", "light.disk.radius=nan"], "light.disk.radius"),
    "sweep light radius inf": (["sweep", "disk.toml", "--param", "light.disk.radius=inf"], "light.disk.radius"),
    "sweep seed nan": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--seed", "nan"], "--seed"),
    "sweep resolution negative": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--resolution", "32x-24"], "--resolution"),
    "sweep workers past the memory": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--workers", "100000"], "--workers"),
    "sweep file cut short": (["sweep", "box.toml", "--file", "cutsweep.toml"], "cutsweep.toml"),
    "sweep file unreadable": (["sweep", "box.toml", "--file", "unreadable.toml"], "unreadable.toml"),
    "sweep file scene missing": (["sweep", "box.toml", "--file", "sweepscene.toml"], "missing.toml"),
    "sweep into /proc": (["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "/proc/hybrid-sweep"], "--out"),
    # regress
    "regress baseline is a folder": (["regress", "folder.toml"], "folder.toml"),
    "regress baseline not utf8": (["regress", "latin1.toml"], "latin1.toml"),
    "regress baseline cut short": (["regress", "cutbaseline.toml"], "cutbaseline.toml"),
    "regress baseline unreadable": (["regress", "unreadable.toml"], "unreadable.toml"),
    "regress check scene missing": (["regress", "checkscene.toml"], "checkscene.toml"),
    "regress check resolution zero": (["regress", "checkres.toml"], "checkres.toml"),
    "regress check technique unknown": (["regress", "checktechnique.toml"], "checktechnique.toml"),
    "regress check option nan": (["regress", "checkoption.toml"], "checkoption.toml"),
    "regress tolerance negative": (["regress", "checktolerance.toml"], "checktolerance.toml"),
    "regress bound inf": (["regress", "boundinf.toml"], "boundinf.toml"),
    "regress external buffer missing": (["regress", "checkexternal.toml"], "missing.npy"),
    "regress reports into a file": (["regress", "boundfail.toml", "--out", "a-file"], "--out"),
    "regress reports into /proc": (["regress", "boundfail.toml", "--out", "/proc/hybrid-regress"], "--out"),
    # recommend
    "recommend missing scene file": (["recommend", "missing.toml"], "missing.toml"),
    "recommend max error not a number": (["recommend", "box.toml", "--max-error", "small"], "--max-error"),
    "recommend resolution zero": (["recommend", "box.toml", "--resolution", "0x24"], "--resolution"),
    "recommend truth nan": (["recommend", "box.toml", "--truth", "tolerance=nan"], "--truth"),
    "recommend seed negative": (["recommend", "box.toml", "--seed", "-1"], "--seed"),
    "recommend out under a file": (["recommend", "box.toml", "--out", "a-file/report"], "a-file"),
    "recommend store of foreign files": (["recommend", "box.toml", "--out", "foreign"], "foreign"),
    # plan
    "plan missing scene file": (["plan", "missing.toml"], "missing.toml"),
    "plan scene not toml": (["plan", "broken.toml"], "broken.toml"),
    "plan unknown option": (["plan", "box.toml", "--bogus"], "--bogus"),
    "plan set nan": (["plan", "box.toml", "-t", "shadow_map", "--set", "shadow_map.slope_bias=nan"], "--set"),
    "plan user shader missing": (["plan", "box.toml", "-t", "missing.glsl"], "missing.glsl"),
    # scenes, the program itself, and python -m hybrid
    "scenes extra argument": (["scenes", "extra"], "extra"),
    "scenes unknown option": (["scenes", "--bogus"], "--bogus"),
    "unknown option before the command": (["--bogus"], "--bogus"),
    "python -m hybrid unknown command": (["-m", "hybrid", "bogus-command"], "bogus-command"),
    "python -m hybrid missing scene file": (["-m", "hybrid", "analyze", "missing.toml"], "missing.toml"),
    "python -m hybrid resolution zero": (["-m", "hybrid", "export", "box.toml", "--resolution", "0x1"], "--resolution"),
    "python -m hybrid regress bound nan": (["-m", "hybrid", "regress", "boundnan.toml"], "boundnan.toml"),
})  # fmt: skip
CHECK = '[[check]]\nscene = "box.toml"\ntechnique = "shadow_map"\n[check.metrics]\nmisclassified = {max = 0.5}\n'
SCENE_VARIANTS.update({
    "empty.toml": "",
    "cut.toml": GOOD_SCENE[: GOOD_SCENE.index("[[light]]") + 20],  # the light's table cut mid-way
    "plain.gltf": "not json\n",
    "meshfolder.toml": GOOD_SCENE.replace('shape = "box"', 'file = "folder.obj"'),
    "meshkind.toml": GOOD_SCENE.replace('shape = "box"', 'file = "fit.npy"'),
    "meshcut.toml": GOOD_SCENE.replace('shape = "box"', 'file = "cut.ply"'),
    "meshempty.toml": GOOD_SCENE.replace('shape = "box"', 'file = "empty.obj"'),
    "meshunreadable.toml": GOOD_SCENE.replace('shape = "box"', 'file = "unreadable.obj"'),
    "empty.obj": "",
    "empty.glsl": "",
    "cut.glsl": "// hybrid: shadow\nfloat user_visibility(vec2 uv, vec2 texel, float depth, vec3 p, vec3 n, vec3 l) {\n    return tex",
    "disk.toml": DISK_SCENE,
    "cutsweep.toml": '[param]\n"shadow_map.size" = [64, 1',
    "sweepscene.toml": 'scene = "missing.toml"\n[param]\n"shadow_map.size" = [64]\n',
    "cutbaseline.toml": CHECK[:60],
    "checkscene.toml": CHECK.replace('"box.toml"', '"missing.toml"'),
    "checkres.toml": CHECK.replace('technique', "resolution = [0, 24]\ntechnique"),
    "checktechnique.toml": CHECK.replace('"shadow_map"', '"raytrace"'),
    "checkoption.toml": CHECK.replace('technique = "shadow_map"', 'technique = "shadow_map"\noptions = {slope_bias = nan}'),
    "checktolerance.toml": CHECK.replace("{max = 0.5}", "{value = 0.1, tolerance = -1}"),
    "boundinf.toml": CHECK.replace("{max = 0.5}", "{max = inf}"),
    "checkexternal.toml": '[[check]]\nscene = "box.toml"\n[check.external]\nvisibility = {sun = "missing.npy"}\n[check.metrics]\nmisclassified = {max = 0.5}\n',
    "cutmap.json": json.dumps({"view": np.eye(4).tolist(), "projection": np.eye(4).tolist(), "size": 64})[:50],
    "map.json": json.dumps({"view": np.eye(4).tolist(), "projection": np.eye(4).tolist(), "size": 64}),
    "sizezero.json": json.dumps({"view": np.eye(4).tolist(), "projection": np.eye(4).tolist(), "size": 0}),
    "sizenan.json": json.dumps({"view": np.eye(4).tolist(), "projection": np.eye(4).tolist(), "size": float("nan")}),
    "list.json": "[1, 2, 3]\n",
    "text.png": "not a png\n",
    "text.exr": "not an exr\n",
})  # fmt: skip
ARRAYS = {
    "x.npy": np.ones((4, 4)),
    "fit.npy": np.ones((24, 32)),
    "rgb.npy": np.ones((24, 32, 3)),
    "texels.npy": np.ones((24, 32, 2)),
    "nan.npy": np.full((24, 32), np.nan),
    "ao200.npy": np.full((24, 32), 200.0),  # an 8-bit AO not divided by 255
    "strings.npy": np.full((24, 32), "1"),  # strings numpy would read as numbers
    "strings3.npy": np.full((24, 32, 2), "1"),
    "complex.npy": np.full((24, 32), 0.5 + 0.5j),
    "negative.npy": np.full((24, 32), -1.0),
    "inf.npy": np.full((24, 32), np.inf),
    "vis255.npy": np.tile(np.array([0.0, 255.0]), (24, 16)),
    "nantexels.npy": np.full((24, 32, 2), np.nan),
}
FOLDERS = ("folder.toml", "folder.glb", "folder.obj", "folder.glsl", "folder.npy", "folder.json", "foreign/sweep/shadow_map")
UNREADABLE = ("unreadable.toml", "unreadable.gltf", "unreadable.obj", "unreadable.glsl", "unreadable.npy", "unreadable.png", "unreadable.exr", "unreadable.json")


def _folder(folder):
    """``folder``, made, holding every file the cases name."""
    folder.mkdir(parents=True)
    (folder / "box.toml").write_text(GOOD_SCENE)
    for name, text in SCENE_VARIANTS.items():
        (folder / name).write_text(text)
    for name, values in ARRAYS.items():
        np.save(folder / name, values)
    for name in FOLDERS:
        (folder / name).mkdir(parents=True)
    for name in UNREADABLE:
        (folder / name).symlink_to("/proc/self/mem")  # a regular file whose read fails with EIO, whoever reads it
    (folder / "foreign" / "sweep" / "shadow_map" / "0123456789abcdef.json").write_text('{"identity": "another sweep", "records": []}\n')
    (folder / "latin1.toml").write_bytes(GOOD_SCENE.replace("box", "b\xf6x").encode("latin-1"))
    (folder / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    (folder / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "huge.obj").write_text("v 0 0 0\nv 1e38 0 0\nv 0 1 0\nf 1 2 3\n")  # finite in float64, past float32's reach
    (folder / "zero.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")  # 0-based: OBJ counts from 1
    (folder / "escape.toml").write_text(GOOD_SCENE.replace('name = "box"', 'name = "../../x"'))
    (folder / "a-file").write_text("not a folder")
    (folder / "plain.glsl").write_text("float f() { return 1.0; }\n")
    (folder / "binary.glsl").write_bytes(b"\xff\xfe\x00// hybrid: shadow\n")
    (folder / "noentry.glsl").write_text("// hybrid: shadow\nfloat f(vec2 t) { return 1.0; }\n")
    identity = np.eye(4).tolist()
    (folder / "nanmap.json").write_text(json.dumps({"view": [[float("nan")] * 4] + identity[1:], "projection": identity, "size": 64}))
    (folder / "zeromap.json").write_text(json.dumps({"view": identity, "projection": np.zeros((4, 4)).tolist(), "size": 64}))
    _cut_copies(folder)
    return folder


def _cut_copies(folder):
    """Whole files of each binary kind, and each cut short as a download or copy is."""
    from PIL import Image

    from hybrid.external.glb import scene_glb
    from hybrid.external.export import ply_float64
    from hybrid.report.exr import write_exr
    from hybrid.scene.builtin import builtin_scene

    write_exr(folder / "whole.exr", {"visibility": np.ones((24, 32), dtype=np.float32)}, {})
    Image.fromarray(np.full((24, 32), 255, dtype=np.uint8)).save(folder / "whole.png")
    np.save(folder / "whole.npy", np.ones((24, 32)))
    (folder / "whole.ply").write_bytes(ply_float64(np.eye(3), np.array([[0, 1, 2]])))
    (folder / "whole.glb").write_bytes(scene_glb(builtin_scene("sphere-over-plane").camera_relative()))
    for kind, keep in (("exr", 400), ("png", 40), ("npy", 100), ("ply", 250), ("glb", 300)):
        (folder / f"cut.{kind}").write_bytes((folder / f"whole.{kind}").read_bytes()[:keep])


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_naming_it_exit_2_and_writes_nothing(hybrid_server, tmp_path, name):
    arguments, named = CASES[name]
    _assert_refused(hybrid_server, _folder(tmp_path / "case"), arguments, named)


# Each command that writes, quiet: a full disk is found while writing, after the progress lines.
WRITERS = {
    "analyze": ["analyze", "box.toml", "-t", "shadow_map", "-q"],
    "compare": ["compare", "box.toml", "--visibility", "sun=fit.npy", "--skip-registration-check", "-q"],
    "export": ["export", "box.toml"],
    "sweep": ["sweep", "box.toml", "--param", "shadow_map.size=64", "-q"],
    "regress": ["regress", "boundfail.toml", "-q"],  # fails, so its report is written
}


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
@pytest.mark.parametrize("command", list(WRITERS))
def test_a_read_only_out_is_refused_before_any_work(hybrid_server, tmp_path, command):
    folder = _folder(tmp_path / "case")
    (folder / "locked").mkdir(mode=0o555)
    _assert_refused(hybrid_server, folder, [*WRITERS[command], "--out", "locked/out"], "--out")


@pytest.mark.parametrize("command", list(WRITERS))
def test_an_out_on_a_full_disk_is_one_line_naming_it_and_leaves_nothing(hybrid_server, tmp_path, small_disk, command):
    folder = _folder(tmp_path / "case")
    disk = small_disk(folder / "disk")
    disk.fill()
    _assert_refused(hybrid_server, folder, [*WRITERS[command], "--out", "disk/out"], "--out")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads a file without read permission")
@pytest.mark.parametrize("arguments, named", [(["analyze", "box.toml"], "box.toml"), (["sweep", "box.toml", "--file", "sweepempty.toml"], "sweepempty.toml"),
                                              (["regress", "boundfail.toml"], "boundfail.toml"), (["analyze", "box.toml", "-t", "noentry.glsl"], "noentry.glsl"),
                                              (["compare", "box.toml", "--visibility", "sun=fit.npy"], "fit.npy")])  # fmt: skip
def test_a_file_without_read_permission_is_one_line_naming_it(hybrid_server, tmp_path, arguments, named):
    folder = _folder(tmp_path / "case")
    (folder / named).chmod(0)
    _assert_refused(hybrid_server, folder, arguments, named)


def _assert_refused(hybrid, folder, arguments, named):
    """``hybrid ARGUMENTS`` run in ``folder``: forked from ``hybrid`` (:class:`killing.Hybrid`), or ``python -m hybrid ...`` where they start with -m.

    It exits 2 with one line on stderr that names the input, no traceback,
    and leaves nothing in ``folder`` (where every case's output goes) or in
    the temp folder it is given (TMPDIR, empty before).
    """
    temp = folder.parent / "tmp"
    temp.mkdir()
    before = _state(folder)
    env = {"COLUMNS": "200", "TMPDIR": str(temp)}
    if arguments[0] == "-m":
        done = subprocess.run([sys.executable, *arguments], cwd=folder, capture_output=True, text=True, timeout=120, env={**os.environ, **env})
        status, stderr = done.returncode, done.stderr
    else:
        done = hybrid.run(arguments, folder, env=env)
        status, stderr = done.status, done.stderr
    lines = stderr.strip().splitlines()
    assert status == 2, (status, stderr[-500:])
    assert len(lines) == 1 and lines[0].startswith("hybrid: error: "), stderr
    assert named in lines[0], f"the line does not name {named!r}: {lines[0]}"
    assert "Traceback" not in stderr
    assert _state(folder) == before, "a refused command wrote or changed files"
    assert not os.listdir(temp), f"a refused command left {os.listdir(temp)} in the temp folder"


def _state(folder):
    """Every path under ``folder``: a file with its size and modification time, a folder by its name alone (a write probe made and removed in it changes its time, not what it holds)."""
    return {str(path.relative_to(folder)): None if path.is_dir() and not path.is_symlink() else (path.lstat().st_size, path.lstat().st_mtime_ns) for path in folder.rglob("*")}
