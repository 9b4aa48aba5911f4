"""Old import path of :mod:`cellnet.app.sweep` (sweeps live in the application layer).

``cellnet.sweep`` *is* that module (the same object).
"""
import sys

from .app import sweep as _sweep

sys.modules[__name__] = _sweep
