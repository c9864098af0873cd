"""What the commands share: the app, the scene argument, option parsing, the analysis settings, output to stderr."""

import sys
from typing import Annotated

import typer

from ..core.errors import HybridError

app = typer.Typer(
    help="Measure real-time shadow and ambient-occlusion techniques against ray-traced (Embree) truth, pixel by pixel.",
    no_args_is_help=True,
    rich_markup_mode=None,  # help texts say "[default: ...]" literally
    add_completion=True,  # --install-completion / --show-completion for bash, zsh, fish, PowerShell
    pretty_exceptions_enable=False,
)


def _version(value: bool):
    if value:
        from .. import __version__

        print(f"hybrid {__version__}")
        raise typer.Exit()


@app.callback()
def _options(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True, help="Print hybrid's version and exit.")] = False):
    """Measure real-time shadow and ambient-occlusion techniques against ray-traced (Embree) truth, pixel by pixel."""

SceneArg = Annotated[
    str,
    typer.Argument(help="A built-in scene name (see 'hybrid scenes'), a .toml scene file, or a glTF file (.gltf, .glb)."),
]


def overrides(settings, shadow_map_size):
    """Technique option overrides {technique: {option: value}} from --set and --shadow-map-size."""
    from ..techniques import TECHNIQUES, parse_setting

    overrides = {}
    if shadow_map_size is not None:
        for name, cls in TECHNIQUES.items():
            if "size" in cls.option_names():
                overrides.setdefault(name, {})["size"] = shadow_map_size
    for text in settings:
        try:
            name, key, value = parse_setting(text)
        except ValueError as err:
            raise HybridError(f"--set {err}") from None
        overrides.setdefault(name, {})[key] = value
    return overrides


TruthOption = typer.Option(
    "--truth",
    help="The AO truth's sampling, OPTION=VALUE (repeatable): tolerance, min_samples, max_samples, samples (a fixed count; 0: adaptive), sequence, seed (the truth's alone) [default: the scene's [truth], else tolerance=0.01, max_samples=2048].",
)


def truth_values(texts):
    """``--truth`` texts as the typed values the truth's sampling takes: ``["tolerance=0.02"]`` -> ``{"tolerance": 0.02}``.

    The command line's only parse of them; names, types and limits are
    checked once, by :meth:`hybrid.truth.ambient_occlusion.TruthSampling.from_values`.
    """
    from dataclasses import fields

    from ..truth.ambient_occlusion import TruthSampling

    kinds = {f.name: type(f.default) for f in fields(TruthSampling)}
    values = {}
    for text in texts or ():
        key, sep, raw = (part.strip() for part in text.partition("="))
        if not sep or key not in kinds:
            raise HybridError(f"--truth {text}: expected OPTION=VALUE with OPTION one of {', '.join(kinds)}")
        try:
            values[key] = kinds[key](raw)
        except ValueError:
            raise HybridError(f"--truth {text}: '{raw}' is not a valid {kinds[key].__name__}") from None
    return values


def say(quiet, text):
    if not quiet:
        print(text, file=sys.stderr, flush=True)
