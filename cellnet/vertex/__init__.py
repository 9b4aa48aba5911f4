"""The 2D vertex model: cells whose walls are shared and mechanically coupled, water
exchanged through those walls (an index-1 DAE integrated by Rodas4).

Modules: :mod:`~cellnet.vertex.model` (:class:`VertexTissue`, its parameters and checks),
:mod:`~cellnet.vertex.topology` (the polygonal complex the kernels read),
:mod:`~cellnet.vertex.assembly` (residual, Jacobian, stage matrix),
:mod:`~cellnet.vertex.stepper` (Rodas4 on the DAE, Newton, stability diagnosis),
:mod:`~cellnet.vertex.run` (one run), :mod:`~cellnet.vertex.recorder` (outputs),
:mod:`~cellnet.vertex.division` (Errera's rule), :mod:`~cellnet.vertex.result`.
"""
from .division import errera_cut  # noqa: F401
from .model import VertexTissue, network_parameters  # noqa: F401
from .result import LossOfStability, VertexResult  # noqa: F401
