"""The core's errors and deprecations as the command line says them: one line, naming the option."""

from __future__ import annotations

import warnings
from contextlib import contextmanager

import click
import numpy as np

from .._checks import SuspensimDeprecationWarning, SuspensionError

__all__ = ["OPTION_OF", "option_of", "option_hint", "OptionError", "Group", "one_line_warnings",
           "NUMERICAL_FAILURES", "numerical_failure"]

#: The core's arguments that the command line spells otherwise. Every other argument is
#: its option in kebab-case (``speed_kmh`` -> ``--speed-kmh``); an index is dropped
#: (``weights[2]`` -> ``--weights``).
OPTION_OF = {
    "height": "--bump-height",
    "length": "--bump-length",
    "side": "--bump-side",
    "bandwidth_hz": "--actuator-bandwidth",
    "lift_off": "--no-lift-off",
    "bump_stops": "--bump-stops",
    "table": "--bump-stops",
    "progression": "--bump-stops",
    "stiffness": "--bump-stop-stiffness",
    "noise.bandwidth_hz": "--sensor-bandwidth",
    "travel_density": "--travel-noise-density",
    "acc_density": "--acc-noise-density",
    "comfort": "--no-comfort",
    "ranges.ms": "--ms-range",
    "ranges.mu": "--mu-range",
    "vehicles": "--design-set",
    "design_set": "--design-set",
    "measures": "--full-state",
}


def _name(argument: str) -> str:
    return argument.split("[", 1)[0]


def option_of(argument: str) -> str:
    """The option that sets the core's ``argument``, e.g. ``"speed_kmh"`` -> ``"--speed-kmh"``."""
    name = _name(argument)
    return OPTION_OF.get(name, "--" + name.replace("_", "-"))


def option_hint(exc: SuspensionError, command: click.Command) -> str:
    """`` (--option)`` for an error about an option of ``command`` that the message spells
    otherwise; empty when the message already names it (``ms``) or the command has none."""
    if exc.argument is None:
        return ""
    option = option_of(exc.argument)
    offered = {o for p in command.params if isinstance(p, click.Option)
               for o in (*p.opts, *p.secondary_opts)}
    if option not in offered or option == "--" + _name(exc.argument):
        return ""
    return f" ({option})"


class OptionError(SuspensionError):
    """A core error restated with the option of the command that it is about."""


class _Command(click.Command):
    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OptionError:
            raise
        except SuspensionError as exc:
            raise OptionError(f"{exc}{option_hint(exc, self)}",
                              argument=exc.argument) from exc


class Group(click.Group):
    """A group whose commands, and whose sub-groups' commands, restate the core's errors
    with their options (:func:`option_hint`)."""

    command_class = _Command
    group_class = type


@contextmanager
def one_line_warnings():
    """Print each :class:`SuspensimDeprecationWarning` as one ``suspensim: warning:`` line
    on stderr (once per place that warns); leave other warnings to Python."""
    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, SuspensimDeprecationWarning):
                click.echo(f"suspensim: warning: {message}", err=True)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.simplefilter("default", SuspensimDeprecationWarning)
        # a floating-point warning (overflow, invalid value) is the one refusal, never extra
        # lines: the core silences it where a NaN is data (a diverged car)
        warnings.simplefilter("error", RuntimeWarning)
        warnings.showwarning = show
        yield


#: What a computation beyond double precision raises, when no check caught it first.
NUMERICAL_FAILURES = (np.linalg.LinAlgError, FloatingPointError, OverflowError,
                      ZeroDivisionError, RuntimeWarning)


def numerical_failure(exc: BaseException) -> str | None:
    """The one line that says a computation failed numerically, or None if ``exc`` is
    not such a failure (a ValueError of NumPy or SciPy about infinities counts)."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if isinstance(exc, SuspensionError):
        return None
    if not isinstance(exc, NUMERICAL_FAILURES) and not (
            isinstance(exc, ValueError) and ("inf" in text.lower() or "nan" in text.lower())):
        return None
    where = ""
    tb = exc.__traceback__
    while tb is not None:
        module = tb.tb_frame.f_globals.get("__name__", "")
        if module.startswith("suspensim.") and not module.startswith("suspensim.cli"):
            where = f" in {module.removeprefix('suspensim.')}"
        tb = tb.tb_next
    return (f"the computation failed numerically{where} ({type(exc).__name__}: {text}): "
            "an input is beyond what double precision can compute; see docs/limits.md")
