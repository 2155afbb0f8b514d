"""Refused web requests: the request field at fault, from the core's argument names."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from pydantic import BaseModel

from .._checks import SuspensionError

__all__ = ["RequestError", "FIELD_OF", "field_of", "fields_of", "refusal"]


class RequestError(SuspensionError):
    """A refused request that knows which field of it is at fault.

    Parameters
    ----------
    message : str
    loc : tuple
        Path of the field in the request body, e.g. ``("controllers", 1, "weights")``.
    """

    def __init__(self, message: str, loc: tuple = ()):
        super().__init__(message)
        self.loc = tuple(loc)


#: The core's arguments that a request body names otherwise; every other argument is the
#: field of its own name, an index its item (``weights[2]`` -> ``("weights", 2)``).
FIELD_OF = {
    "height": "bump_height",
    "bandwidth_hz": "actuator_bandwidth",
    "length": "bump_length",
    "ranges.ms": "ms_range",
    "ranges.mu": "mu_range",
    "travel_density": "travel_noise_density",
    "acc_density": "acc_noise_density",
    "noise.bandwidth_hz": "sensor_bandwidth_hz",
}
def field_of(argument: str | None, model: type[BaseModel]) -> tuple:
    """The path of the field of ``model`` that sets the core's ``argument``, or ``()``.

    Examples
    --------
    >>> from suspensim.web.models import AnalyzeRequest, LQRDesignRequest
    >>> field_of("weights[2]", LQRDesignRequest)
    ('weights', 2)
    >>> field_of("acc_noise", AnalyzeRequest), field_of("allow_unstable", AnalyzeRequest)
    (('acc_noise',), ())
    """
    if argument is None:
        return ()
    name, _, index = argument.partition("[")
    field = FIELD_OF.get(name, name)
    if field not in model.model_fields:
        return ()
    return (field, int(index.rstrip("]"))) if index else (field,)


@contextmanager
def fields_of(model: type[BaseModel], *, within: tuple = (), label: str = "",
               default: tuple = ()) -> Iterator[None]:
    """Restate the core's errors as RequestErrors at their field of ``model`` (under
    ``within``, else ``default``), their message after ``label``."""
    try:
        yield
    except RequestError:
        raise
    except SuspensionError as exc:
        loc = field_of(exc.argument, model) or default
        raise RequestError(f"{label}{exc}", (*within, *loc)) from None


def refusal(exc: ValueError) -> tuple[str, tuple]:
    """What to tell the client, and the request field at fault (``()`` for none).

    A SuspensionError says it in the core's words; another ValueError (e.g. LinAlgError)
    is a request inside the model bounds that the numerics cannot take.
    """
    if isinstance(exc, RequestError):
        return str(exc), exc.loc
    if isinstance(exc, SuspensionError):
        return str(exc), ()
    return f"the request could not be computed: {exc}", ()
