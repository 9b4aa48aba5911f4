"""What the self-similar and tip adapters share: steady solutions for a list of ``k``."""
from __future__ import annotations

from cellnet.app.schema import SceneError


def simulated_time(scene):
    """None: a steady solution has no simulated time."""
    return None


def check_sweep(name, scene):
    """``<model>.k`` is the model's own list: every point solves all of its values."""
    model = scene["model"]
    if name == f"{model}.k":
        raise SceneError(f"sweep.{name}", f"not available: {model}.k is the model's own "
                                          f"list of k (put every value there; each point "
                                          f"of the sweep solves all of them)")


def final_profiles(result):
    """The full solutions' pressure and nodes ``s``, shape (n_k, n_nodes), NaN padded."""
    import numpy as np

    from cellnet.app.sweep import padded_stack

    return {"pressure": padded_stack([np.asarray(full.p) for _, full, _ in result]),
            "s": padded_stack([np.asarray(full.s) for _, full, _ in result])}
