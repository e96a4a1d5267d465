"""Problem classes: the :class:`~.base.Problem` protocol, :mod:`.oscillators` and :mod:`.field`."""

from .base import Problem

__all__ = ["Problem"]
