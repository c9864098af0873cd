"""Loading GLSL programs from the ``shaders/`` folder.

The convention is moderngl-window's: one ``.glsl`` file per program, with
``#version`` on line 1 and each stage behind a guard::

    #version 330 core
    #include "fullscreen.glsl"

    #ifndef BLUR_RADIUS
    #define BLUR_RADIUS 4           // a default that load_program may override
    #endif

    #if defined FRAGMENT_SHADER
    out vec4 color;
    void main() { ... }
    #endif

To build one stage, the loader keeps the ``#version`` line first, adds
``#define <STAGE>_SHADER`` and the caller's ``#define KEY VALUE`` lines (which
therefore win over the file's ``#ifndef`` defaults), and expands
``#include "name.glsl"`` lines (paths relative to ``shaders/``; each file is
included once per program, the first time it is named). It emits
``#line <line> <file-index>`` directives so that the compiler's line numbers
refer to the original files; GLSL source-string numbers must be integers, so
each program keeps a table from index to file name (the program file is 0,
then files in the order they are first included), and :func:`map_log`
translates the driver's ``index:line`` references back to ``file.glsl:line``.

A file of the folder may be stood in for by a file elsewhere (``stand_ins``:
a user's shader in place of hybrid's stub, :mod:`hybrid.techniques.user_shader`):
it is read from its own path, named by its own name in the log, and a
program that fails to compile with it is reported as that file's failure,
since hybrid's own files compile without it.

Mesa (llvmpipe included) reports semantic errors, such as an undeclared
identifier, with source-string number 0 whatever the ``#line`` said: only
syntax errors keep it. So the file index is also carried in the line number:
line ``L`` of file ``i`` is numbered ``i * LINES_PER_FILE + L``. The program
file's own lines keep their numbers, and :func:`map_log` decodes the file
from the line number alone.
"""

from __future__ import annotations

import math
import numbers
import posixpath
import re
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING

from hybrid.core.errors import HybridError, one_line

if TYPE_CHECKING:
    import moderngl

__all__ = [
    "LINES_PER_FILE",
    "STAGES",
    "ShaderError",
    "load_program",
    "map_log",
    "preprocess",
    "program_stages",
    "shader_dir",
]

STAGES = ("vertex", "geometry", "fragment")
"""The stages a program file may define, in pipeline order."""

SHADER_SUFFIX = ".glsl"

LINES_PER_FILE = 100_000
"""Line-number stride between a program's files (see the module docstring)."""

_VERSION_RE = re.compile(r"\s*#\s*version\b")
_INCLUDE_RE = re.compile(r'\s*#\s*include\s+"(?P<name>[^"]+)"\s*(?://.*)?$')
_IDENTIFIER_RE = re.compile(r"[A-Za-z_]\w*\Z")
# `#if defined VERTEX_SHADER`, `#if defined(VERTEX_SHADER)`, `#ifdef VERTEX_SHADER`, `#elif ...`
_GUARD_RE = re.compile(
    r"^\s*#\s*(?:ifdef\s+|(?:el)?if\s+defined\s*\(?\s*)(VERTEX|GEOMETRY|FRAGMENT)_SHADER\b",
    re.MULTILINE,
)
# A driver's reference to a source position at the start of a log line:
# Mesa `0:12(5):`, Khronos/AMD `ERROR: 0:12:`, NVIDIA `0(12) :`.
_LOG_REFERENCE_RE = re.compile(
    r"^(?P<prefix>\s*(?:ERROR|WARNING):\s*)?"
    r"\d+(?::(?P<line>\d+)(?:\((?P<column>\d+)\))?|\((?P<nv_line>\d+)\))",
    re.MULTILINE,
)

_programs: weakref.WeakKeyDictionary[moderngl.Context, dict[tuple, moderngl.Program]] = (
    weakref.WeakKeyDictionary()
)


class ShaderError(HybridError):
    """A shader file is missing, malformed, or fails to compile or link."""


@dataclass(frozen=True)
class _Source:
    """A program file with its includes expanded, before any stage header."""

    version: str
    """The file's ``#version`` line."""
    body: tuple[str, ...]
    """The lines after ``#version``, with ``#line`` directives."""
    files: tuple[str, ...]
    """File names relative to the shader folder (a stand-in's own), indexed by source-string number."""
    blamed: str
    """The file a compile error is reported under: the program's, or the stand-in's it reads."""


def shader_dir() -> Path:
    """Return the folder that holds the GLSL sources.

    An installed wheel carries them inside the package (``hybrid/shaders``);
    a source checkout keeps them at the repository root (``shaders/``).
    """
    package = Path(__file__).parents[1]  # hybrid/
    packaged = package / "shaders"
    if packaged.is_dir():
        return packaged
    return package.parent / "shaders"


def preprocess(
    name: str,
    stage: str,
    defines: Mapping[str, object] | None = None,
    *,
    root: Path | str | None = None,
    stand_ins: Mapping[str, Path] | None = None,
) -> str:
    """Return the GLSL source of one stage of program ``name``, ready to compile.

    Parameters
    ----------
    name : str
        The program file, relative to the shader folder; ``.glsl`` may be left out.
    stage : {"vertex", "geometry", "fragment"}
        The stage to build: ``#define <STAGE>_SHADER`` selects its guarded section.
    defines : mapping, optional
        ``#define KEY VALUE`` lines to add after the stage macro. Values are
        ints, finite floats, bools (as 1/0), strings (verbatim) or None (a
        bare ``#define KEY``).
    root : path, optional
        The shader folder; :func:`shader_dir` by default.
    stand_ins : mapping, optional
        ``{file: path}``: files of the folder read from ``path`` instead.
    """
    return _assemble(_expand(_program_file(name), _Folder.of(root, stand_ins)), stage, defines or {})


def program_stages(name: str, *, root: Path | str | None = None) -> tuple[str, ...]:
    """Return the stages that program ``name`` (or a file it includes) guards, in pipeline order."""
    return _stages(_expand(_program_file(name), _Folder.of(root, None)))


def load_program(
    ctx: moderngl.Context,
    name: str,
    defines: Mapping[str, object] | None = None,
    *,
    varyings: Sequence[str] | None = None,
    root: Path | str | None = None,
    stand_ins: Mapping[str, Path] | None = None,
) -> moderngl.Program:
    """Compile and link program ``name``, or return it from this context's cache.

    Every stage the file guards is built with :func:`preprocess` and the same
    ``defines``; ``varyings`` are captured by transform feedback. Programs are
    cached per context, file, defines and varyings, so passes may ask again
    every frame. ``root`` and ``stand_ins`` as :func:`preprocess` takes them.

    Raises
    ------
    ShaderError
        If a file is missing, an include cycles, there is no vertex stage, or
        the driver rejects the program; compiler messages point at
        ``file.glsl:line`` in the original files.
    """
    file, folder = _program_file(name), _Folder.of(root, stand_ins)
    defines = dict(defines or {})
    key = (
        file,
        folder.key,
        tuple(sorted(_define_lines(defines))),
        tuple(varyings) if varyings is not None else None,
    )
    cache = _programs.setdefault(ctx, {})
    if key not in cache:
        cache[key] = _build(ctx, _expand(file, folder), defines, varyings)
    return cache[key]


def map_log(log: str, files: Sequence[str]) -> str:
    """Rewrite a driver's ``index:line(column)`` references as ``file:line:column``.

    ``files[i]`` names the program's file ``i``, and the line numbers are
    those of the ``#line`` directives that :func:`preprocess` writes: the file
    is decoded from the line number, not from the index the driver prints
    (which Mesa does not always keep). References to an unknown file are left
    as they are. For example, with ``files = ["ssao.glsl", "common.glsl"]``,
    ``"0:12(5): error: x"`` becomes ``"ssao.glsl:12:5: error: x"`` and
    ``"0:100003(9): error: y"`` becomes ``"common.glsl:3:9: error: y"``.
    """

    def replace(match: re.Match[str]) -> str:
        index, line = divmod(int(match["line"] or match["nv_line"]), LINES_PER_FILE)
        if index >= len(files):
            return match[0]
        column = f":{match['column']}" if match["column"] else ""
        return f"{match['prefix'] or ''}{files[index]}:{line}{column}"

    return _LOG_REFERENCE_RE.sub(replace, log)


@dataclass(frozen=True)
class _Folder:
    """Where a program's files are read: the shader folder, with some of its files stood in for."""

    root: Path
    stand_ins: tuple[tuple[str, Path], ...]

    @classmethod
    def of(cls, root: Path | str | None, stand_ins: Mapping[str, Path] | None) -> _Folder:
        folder = shader_dir() if root is None else Path(root)
        return cls(folder, tuple(sorted((name, Path(path)) for name, path in (stand_ins or {}).items())))

    @property
    def key(self) -> tuple:
        """What makes two folders give the same programs."""
        return (str(self.root.resolve()), tuple((name, str(path.resolve())) for name, path in self.stand_ins))

    def path(self, file: str) -> Path:
        return dict(self.stand_ins).get(file, self.root / file)

    def shown(self, file: str) -> str:
        """The name the log and errors give ``file``: a stand-in's own."""
        return self.path(file).name if file in dict(self.stand_ins) else file


def _program_file(name: str) -> str:
    return name if name.endswith(SHADER_SUFFIX) else name + SHADER_SUFFIX


def _expand(file: str, root: _Folder) -> _Source:
    """Read program ``file`` and expand its includes, numbering files from 0."""
    lines = _read_lines(root, file, included_from=None)
    if not lines or not _VERSION_RE.match(lines[0]):
        raise ShaderError(f"{file}:1: a program file must start with its #version line")
    files = [file]
    body = [_line_directive(2, 0), *_expand_includes(root, lines[1:], 2, (file,), files)]
    blamed = next((root.shown(f) for f in files if f in dict(root.stand_ins)), file)
    return _Source(version=lines[0], body=tuple(body), files=tuple(root.shown(f) for f in files), blamed=blamed)


def _expand_includes(
    root: _Folder, lines: Sequence[str], first_line: int, chain: tuple[str, ...], files: list[str]
) -> list[str]:
    """Replace the ``#include`` lines of ``chain[-1]`` (whose lines start at ``first_line``).

    ``chain`` is the include path from the program file, to detect cycles;
    ``files`` is the program's file table, extended as new files are met.
    """
    index = files.index(chain[-1])
    out: list[str] = []
    for number, line in enumerate(lines, first_line):
        match = _INCLUDE_RE.match(line)
        if match is None:
            out.append(line)
            continue
        target = posixpath.normpath(match["name"])
        if target in chain:
            raise ShaderError("include cycle: " + " -> ".join((*chain, target)))
        if target not in files:
            files.append(target)
            included = _read_lines(root, target, included_from=f"{chain[-1]}:{number}")
            out.append(_line_directive(1, len(files) - 1))
            out += _expand_includes(root, included, 1, (*chain, target), files)
        # Back in this file: the line after the #include.
        out.append(_line_directive(number + 1, index))
    return out


def _read_lines(root: _Folder, file: str, *, included_from: str | None) -> list[str]:
    path = root.path(file)
    if not path.is_file():
        if included_from is None:
            raise ShaderError(f'shader program "{file}" not found in {root.root}')
        raise ShaderError(f'{included_from}: included file "{file}" not found in {root.root}')
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise ShaderError(f"{path}: not a text file (GLSL is UTF-8 text)") from None
    if len(lines) >= LINES_PER_FILE:
        raise ShaderError(f"{file}: a shader file must have fewer than {LINES_PER_FILE} lines")
    return lines


def _line_directive(line: int, index: int) -> str:
    # GLSL 3.30+ (as C): the line *after* the directive gets the number given.
    return f"#line {index * LINES_PER_FILE + line} {index}"


def _assemble(source: _Source, stage: str, defines: Mapping[str, object]) -> str:
    if stage not in STAGES:
        raise ValueError(f"stage must be one of {', '.join(STAGES)}, got {stage!r}")
    header = [source.version, f"#define {_stage_macro(stage)}", *_define_lines(defines)]
    return "\n".join([*header, *source.body]) + "\n"


def _stage_macro(stage: str) -> str:
    return f"{stage.upper()}_SHADER"


def _define_lines(defines: Mapping[str, object]) -> list[str]:
    return [_define_line(key, value) for key, value in defines.items()]


def _define_line(key: str, value: object) -> str:
    if not isinstance(key, str) or not _IDENTIFIER_RE.match(key):
        raise ValueError(f"a shader define needs an identifier as its name, got {key!r}")
    if value is None:
        return f"#define {key}"
    return f"#define {key} {_glsl_literal(key, value)}"


def _glsl_literal(key: str, value: object) -> str:
    # bool before Integral: True must become 1, usable in `#if KEY`.
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"shader define {key} must be finite, got {number}")
        return repr(number)  # always has '.' or 'e', so GLSL reads a float
    if isinstance(value, str):
        if "\n" in value:
            raise ValueError(f"shader define {key} must fit on one line, got {value!r}")
        return value
    raise TypeError(f"shader define {key} must be a number, bool, str or None, got {value!r}")


def _stages(source: _Source) -> tuple[str, ...]:
    found = {macro.lower() for macro in _GUARD_RE.findall("\n".join(source.body))}
    return tuple(stage for stage in STAGES if stage in found)


def _build(
    ctx: moderngl.Context,
    source: _Source,
    defines: Mapping[str, object],
    varyings: Sequence[str] | None,
) -> moderngl.Program:
    stages = _stages(source)
    if "vertex" not in stages:
        raise ShaderError(
            f"{source.files[0]}: no `#if defined {_stage_macro('vertex')}` section; "
            "every program needs a vertex stage"
        )
    sources = {f"{stage}_shader": _assemble(source, stage, defines) for stage in stages}
    import moderngl  # only a GL build needs it (see gl.py)

    try:
        return ctx.program(**sources, varyings=tuple(varyings or ()))
    except moderngl.Error as exc:
        raise ShaderError(f"{source.blamed}: {one_line(map_log(str(exc), source.files))}") from exc
