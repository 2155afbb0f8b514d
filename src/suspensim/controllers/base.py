"""The base of the controller families: a name and the law it runs at a time step."""

from __future__ import annotations

from ..law import DiscreteLaw
from .parameters import Parameter

__all__ = ["Controller"]


class Controller:
    """Base of the controller families: a name and the law it runs at a time step.

    Subclasses are frozen dataclasses designed on a nominal car; ``law(dt)`` returns the
    :class:`DiscreteLaw` that runs in every car of a batch, whatever its true masses.
    """

    name: str = "controller"

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """The settings :func:`~suspensim.controllers.make_controller` takes for this
        family (none by default); the CLI, the HTTP API and the page are built from them."""
        return ()

    def law(self, dt: float) -> DiscreteLaw:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> dict:
        """JSON-ready description of the design."""
        return {"controller": self.name}

