"""The shared numerics of every model: the one compiled Rodas4 time loop and its stage
solvers (:mod:`~cellnet.numerics._kernels`, :mod:`~cellnet.numerics._ldl` sparse
Cholesky/LDL^T, :mod:`~cellnet.numerics._amg` AMG-CG), the stage-solver rule and the water
ledger (:mod:`~cellnet.numerics.integrate`), trackers (progress, checkpoints), errors, the
input-validation rule and atomic file writes.

Nothing here knows of tissues, models, scenes or the command line.
"""
