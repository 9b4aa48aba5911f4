"""The errors and warnings of cellnet's models, in one light module that every model (and
``continuum``) can raise without loading any solver."""
from __future__ import annotations


class IntegrationError(RuntimeError):
    """A run stopped for a numerical reason (or because a tracker stopped it); ``.partial``
    holds what was computed so far (up to the last completed output time)."""

    def __init__(self, message, partial=None):
        super().__init__(message)
        self.partial = partial


class ConservationWarning(RuntimeWarning):
    """The water balance of a finished run is off by more than round-off."""
