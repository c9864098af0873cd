"""The command line: one module per command (``analyze``, ``compare``, ``export``, ``regress``, ``sweep``, ``recommend``, ``plan``, ``scenes``).

Heavy modules (GL, Embree, SciPy, trimesh, matplotlib) are imported inside the
commands, so ``hybrid --help`` and ``hybrid scenes`` stay instant. Expected
problems (bad input, no GL) end with one line on stderr and exit status 2;
only bugs show a traceback.
"""

import signal
import sys

from ..core.errors import HybridError

__all__ = ["app", "main"]

#: What typer returns for a Ctrl-C inside a command (it turns the KeyboardInterrupt into Exit(130)).
INTERRUPTED = 130


def main():
    """Entry point: every expected problem ends with one line on stderr.

    A HybridError (bad input, no GL) and every usage error the option parser
    finds (an unknown option, a value out of range, a missing argument) exit
    with status 2; Ctrl-C, whenever it comes, "interrupted" and 130; a
    command's own status (recommend's 1) passes through. Only bugs show a
    traceback. Everything is imported inside the guard: a Ctrl-C while typer
    and the commands load is as clean as one during a run.
    """
    try:
        code = _app()(standalone_mode=False)
    except KeyboardInterrupt:
        _fail("interrupted", INTERRUPTED)
    except HybridError as err:
        _fail(cli_message(err), 2)
    except Exception as err:
        _parser_error(err)
    if code == INTERRUPTED:
        _fail("interrupted", INTERRUPTED)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the work is done: a Ctrl-C while the interpreter tears down could only print a traceback
    sys.exit(code if isinstance(code, int) else 0)


def __getattr__(name):
    """``app``, the typer app with every command registered, loaded on first use so that :func:`main` loads it inside its guard."""
    if name != "app":
        raise AttributeError(f"module 'hybrid.cli' has no attribute {name!r}")
    return _app()


def _app():
    from . import analyze, compare, export, plan, recommend, regress, scenes, sweep  # noqa: F401  (each registers its command)
    from .common import app

    return app


def _parser_error(err):
    """The option parser's errors (click's, as typer carries them) as one line; anything else is a bug and is raised again."""
    import typer

    if isinstance(err, typer.Abort):  # Ctrl-C or end of input at a prompt
        _fail("interrupted", INTERRUPTED)
    if not isinstance(err, typer.TyperException):
        raise err
    if type(err).__name__ == "NoArgsIsHelpError":  # bare `hybrid`: the help, as usage
        print(err.format_message())
        sys.exit(2)
    context = getattr(err, "ctx", None)
    hint = f" (see '{context.command_path} --help')" if context is not None else ""
    _fail(err.format_message() + hint, getattr(err, "exit_code", 2))


#: The option of each setting a HybridError may name (its ``fields``): the library says settings, the CLI its options.
OPTIONS = {
    "resolution": "--resolution",
    "out": "--out",
    "shadow_map_size": "--shadow-map-size",
    "set": "--set",
    "skip_registration_check": "--skip-registration-check",
    "truth": "--truth",
    "options": "--set",  # the API's {technique: {option: value}}
    "params": "--param",
    "metrics": "--metric",
    "scheduler": "--scheduler",
    "workers": "--workers",
    "seed": "--seed",
    "name": "--name",
    "visibility": "--visibility",
    "ao": "--ao",
    "ao_definition": "--ao-definition",
    "texels": "--texels",
    "shadow_maps": "--shadow-map",
}


def cli_message(err):
    """``err``'s message with the CLI's options: a leading setting becomes its option, others are added at the end."""
    text, fields = str(err), [field for field in err.fields if field in OPTIONS]
    if fields and (text.startswith(fields[0] + " ") or text.startswith(fields[0] + ":")):
        return OPTIONS[fields[0]] + text[len(fields[0]):]
    return text + (f" ({', '.join(OPTIONS[field] for field in fields)})" if fields else "")


def _fail(message, status):
    print(f"hybrid: error: {message}", file=sys.stderr)
    sys.exit(status)
