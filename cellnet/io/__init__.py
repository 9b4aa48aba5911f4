"""Input and output of runs: HDF5 run files with named dimensions
(:mod:`~cellnet.io.storage`), VTK/ParaView export (:mod:`~cellnet.io.export`) and drawings of
tissues as their cells (:mod:`~cellnet.io.drawing`).
"""
