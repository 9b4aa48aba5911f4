"""What every time-dependent run returns besides its own fields.

The result classes of the models (:class:`cellnet.TissueResult`, :class:`cellnet.VertexResult`,
:class:`continuum.FieldResult`, :class:`continuum.RodResult`,
:class:`continuum.MorphoelasticResult`) are dataclasses of their output times ``t`` and
fields that inherit these run fields, keyword-only so that each model lists its own fields
first.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["RunResult"]


@dataclass(kw_only=True)
class RunResult:
    """The run fields shared by every model's result.

    Attributes
    ----------
    stats : dict
        Counters (steps, rejected steps, solves, right-hand sides, Jacobians), the water
        ledger (``exchanged_volume``, ``water_balance_error``), the method, the stage solver
        and the compile and run seconds.
    success : bool
        False for the partial result of a run that stopped early (carried by
        :class:`cellnet.numerics.errors.IntegrationError`).
    message : str
        Why the run ended.
    """

    stats: dict = field(default_factory=dict)
    success: bool = True
    message: str = ""
