"""The command line: parse, call one core function, print or write."""

from __future__ import annotations

import importlib
import sys

import click

from .._checks import SuspensionError
from .._kernel import set_compile_notice
from .._version import __version__
from ._errors import NUMERICAL_FAILURES, Group, numerical_failure, one_line_warnings

__all__ = ["cli", "main"]

#: Modules that add commands to the group, imported when the CLI starts.
_COMMAND_MODULES = ("design", "run", "reproduce", "export", "app", "study", "beyond", "modes", "road")


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="suspensim")
def cli():
    """suspensim: design and evaluate active-suspension controllers.

    \b
    Examples:
      suspensim design fslqr --json
      suspensim analyze --controller fslqr --road-class C --speed-kmh 35
      suspensim simulate --controller lqr --road bump --plot bump.png
      suspensim reproduce --out results
      suspensim modes --vehicle examples/vehicles/full.toml
    """


def _register():
    for name in _COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}")


def _compile_notice() -> None:
    """The first simulation of a fresh install compiles the kernel: say so before the silence."""
    click.echo("suspensim: compiling the simulation kernel, once for this install "
               "(20-50 s); later runs load it from the disk cache", err=True)


def main(argv=None) -> None:
    """Entry point of the ``suspensim`` script: errors are one line and exit status 2,
    deprecations one ``suspensim: warning:`` line each."""
    _register()
    set_compile_notice(_compile_notice)
    try:
        with one_line_warnings():
            result = cli.main(args=argv, prog_name="suspensim", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("suspensim: aborted", err=True)
        sys.exit(130)
    except click.UsageError as exc:
        click.echo(f"suspensim: error: {exc.format_message()}", err=True)
        sys.exit(2)
    except click.ClickException as exc:
        click.echo(f"suspensim: error: {exc.format_message()}", err=True)
        sys.exit(exc.exit_code)
    except SuspensionError as exc:
        click.echo(f"suspensim: error: {exc}", err=True)
        sys.exit(2)
    except OSError as exc:
        click.echo(f"suspensim: error: {exc}", err=True)
        sys.exit(2)
    except (*NUMERICAL_FAILURES, ValueError) as exc:
        line = numerical_failure(exc)
        if line is None:
            raise
        click.echo(f"suspensim: error: {line}", err=True)
        sys.exit(2)
    sys.exit(result if isinstance(result, int) else 0)
