"""Techniques written as one GLSL file by a user: a shadow filter on hybrid's shadow map, or a screen-space AO.

Register one by path (``hybrid analyze SCENE -t my_shadows.glsl``); its
options and meaning come from the comment lines at the top of the file::

    // hybrid: shadow                        (or: ao)
    // name: my_pcf                          (default: the file's stem)
    // description: a 5x5 tent filter
    // definition: cosine,none,1             (ao only: what it estimates; the radius is the `radius` option)
    // option: width int 5 filter width in texels

Each option becomes a ``#define`` of its upper-cased name (``WIDTH``) and an
option of the technique (``--set my_pcf.width=3``, in metrics.json and
``--help``). The file defines one function:

- ``shadow``: ``float user_visibility(vec2 tile, vec2 texel, float depth,
  vec3 p, vec3 n, vec3 l)``, the visibility of G-buffer point ``p``
  (normal ``n``, unit ``l`` toward the light) in a uniform shadow map fitted
  as ``shadow_map`` fits it, with the family's biases applied: ``texel`` is
  the lookup's position in texels of the map, ``depth`` its biased light
  depth, and ``compare(tile, texel, depth)`` one nearest-texel test (1 lit);
  ``map_size`` and the other uniforms of shaders/shadow_lookup.glsl are in
  scope. The result is a hard-shadow result, compared like every other.
- ``ao``: ``float user_ao(ivec2 pixel)`` for every covered pixel, with the
  helpers of shaders/ao_common.glsl (``view_position``, ``view_normal``,
  ``linear_depth``, ``project``, ``pixel_noise``, ``radius``, ...); the
  result is compared with the truth of the declared definition.

The entry point is looked for when the file is registered, so a file
without it is refused before any work; a compile error names the user's
file and line. hybrid's stand-in for the function is read from the user's
file instead (the loader's ``stand_ins``): nothing is copied or linked
into a temporary folder. A packaged technique
instead registers a Python class through the ``hybrid.techniques`` entry
point group (see :func:`hybrid.techniques.load_all`).
"""

import os
import re
from dataclasses import make_dataclass
from pathlib import Path

from ..core.errors import HybridError, unreadable
from ..raster.shader_loader import load_program
from ..core.results import Definition
from .screen_space_ao.family import AOOptions, AOTechnique, ScreenSpaceAOPass
from .shadow_maps.family import LOOKUP_SHADER
from .shadow_maps.shadow_map import ShadowMapTechnique
from .technique import TECHNIQUES, option

KINDS = {"shadow": "user_shadow.glsl", "ao": "user_ao_body.glsl"}  # the stand-in each kind replaces
#: The function each kind's file defines: (name, parameter types), as hybrid's shaders call it.
ENTRY_POINTS = {
    "shadow": ("user_visibility", ("vec2", "vec2", "float", "vec3", "vec3", "vec3")),
    "ao": ("user_ao", ("ivec2",)),
}
TYPES = {"int": int, "float": float, "bool": lambda text: text.lower() in ("1", "true", "yes")}
_HEADER = re.compile(r"^\s*//\s*(hybrid|name|description|definition|option)\s*:\s*(.*?)\s*$")
_COMMENTS = re.compile(r"//[^\n]*|/\*.*?\*/", re.DOTALL)
_QUALIFIERS = {"in", "const", "highp", "mediump", "lowp"}


def register_user_shader(path):
    """Register the technique of the GLSL file ``path``; returns its name (the file is read now)."""
    path = Path(os.path.abspath(path))  # absolute, but as the user named it: a link's target is not what they typed
    text = _text(path)
    header = _header(path, text)
    name = header.get("name", path.stem)
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise HybridError(f"{path}: name '{name}': use letters, digits and '_', starting with a letter")
    if name in TECHNIQUES and getattr(TECHNIQUES[name], "source", None) != path:
        raise HybridError(f"{path}: a technique called '{name}' exists already; give the file another `// name:`")
    fields = [(n, kind, option(default, text)) for n, kind, default, text in header["options"]]
    make = _shadow_technique if header["hybrid"] == "shadow" else _ao_technique
    technique = make(name, path, header, fields)
    _check_entry_point(path, text, header["hybrid"])  # after the header's own faults, which the header names
    TECHNIQUES[name] = technique
    return name


def _text(path):
    if not path.is_file():
        raise HybridError(f"{path}: no such shader file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise HybridError(f"{path}: not a text file (a GLSL shader is UTF-8 text)") from None
    except OSError as err:
        raise HybridError(unreadable(path, err)) from None


def _header(path, text):
    header, options = {}, []
    for number, line in enumerate(text.splitlines(), 1):
        match = _HEADER.match(line)
        if match is None:
            if line.strip() and not line.lstrip().startswith(("//", "#version")):
                break  # the header ends at the first line of code
            continue
        key, value = match.groups()
        if key == "option":
            options.append(_option(path, number, value))
        else:
            header[key] = value
    if header.get("hybrid") not in KINDS:
        raise HybridError(f"{path}: the first comment lines must say `// hybrid: shadow` or `// hybrid: ao`")
    header["options"] = options
    return header


def _check_entry_point(path, text, kind):
    """Refuse a file that does not define its kind's function with the parameters hybrid calls it with.

    Left to the compiler, the call in hybrid's own shader would fail, and
    the error would name that shader, not the user's file.
    """
    name, types = ENTRY_POINTS[kind]
    signature = f"float {name}({', '.join(types)})"
    code = _COMMENTS.sub(" ", text)
    found = re.search(rf"\bfloat\s+{name}\s*\(([^)]*)\)\s*{{", code)
    if found is None:
        raise HybridError(f"{path}: defines no `{signature}`; a `// hybrid: {kind}` file must")
    given = tuple(next(word for word in param.split() if word not in _QUALIFIERS) for param in found[1].split(",") if param.strip())
    if given != types:
        raise HybridError(f"{path}: {name} takes ({', '.join(given)}); hybrid calls `{signature}`")


def _option(path, number, text):
    parts = text.split(None, 3)
    if len(parts) < 3 or parts[1] not in TYPES or not re.fullmatch(r"[a-z][a-z0-9_]*", parts[0]):
        raise HybridError(f"{path}:{number}: expected `// option: NAME int|float|bool DEFAULT meaning`, got '{text}'")
    try:
        default = TYPES[parts[1]](parts[2])
    except ValueError:
        raise HybridError(f"{path}:{number}: option {parts[0]}: '{parts[2]}' is not a {parts[1]}") from None
    kind = bool if parts[1] == "bool" else TYPES[parts[1]]
    return parts[0], kind, default, parts[3] if len(parts) > 3 else ""


def _defines(options, names_):
    return {name.upper(): (int(v) if isinstance(v, bool) else v) for name, v in ((n, getattr(options, n)) for n in names_)}


def _shadow_technique(name, path, header, fields):
    options = make_dataclass(f"{name}_options", fields, bases=(ShadowMapTechnique.Options,), frozen=True)
    own = [f[0] for f in fields]

    def lookup_program(self, ctx, defines):
        return load_program(ctx, LOOKUP_SHADER, {**defines, "FILTER": 4, **_defines(self.options, own)}, stand_ins={KINDS["shadow"]: path})

    attributes = {
        "name": name,
        "description": header.get("description", f"user shadow filter {path.name} on a uniform shadow map"),
        "order": 40,
        "Options": options,
        "source": path,
        "lookup_program": lookup_program,
    }
    return type(f"UserShadow_{name}", (ShadowMapTechnique,), attributes)


def _ao_technique(name, path, header, fields):
    try:
        declared = Definition.parse(header.get("definition", "uniform,none"))
    except ValueError as err:
        raise HybridError(f"{path}: definition {err}") from None
    options = make_dataclass(f"{name}_options", fields, bases=(AOOptions,), frozen=True)
    own = [f[0] for f in fields]
    shader = path.stem

    class UserAOPass(ScreenSpaceAOPass):
        def __init__(self, technique, seed):
            self.shader, self.stand_ins = "user_ao", {KINDS["ao"]: path}
            super().__init__(technique, seed)
            self.description = f"{name}: {technique.description} ({path.name})"

        def defines(self):
            return _defines(self.config, own)

    attributes = {
        "name": name,
        "description": header.get("description", f"user AO {shader}"),
        "order": 45,
        "Options": options,
        "source": path,
        "definition": lambda self: Definition(declared.weighting, declared.falloff, self.options.radius),
        "render_pass": lambda self, settings: UserAOPass(self, settings.seed),
    }
    return type(f"UserAO_{name}", (AOTechnique,), attributes)
