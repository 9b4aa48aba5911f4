"""Where tissues come from: the network data class :class:`~cellnet.tissues.network.CellNetwork`,
its builders (chains and lattices, Voronoi tissues, networkx graphs, segmented label images)
and the cell complexes (:class:`~cellnet.tissues.geometry.CellComplex`) they keep.

Tissues know nothing of the models that run on them.
"""
