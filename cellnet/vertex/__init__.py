"""The 2D vertex model: cells whose walls are shared and mechanically coupled, water
exchanged through those walls (an index-1 DAE integrated by Rodas4).

Public names: :class:`VertexTissue`, :class:`VertexResult`, :class:`LossOfStability`,
:func:`network_parameters` (the network model's parameters of a honeycomb), :func:`errera_cut`.
"""
from .model import (LossOfStability, VertexResult, VertexTissue, errera_cut,  # noqa: F401
                    network_parameters)
