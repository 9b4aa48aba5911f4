"""Old import path of :mod:`cellnet.app.scene` (scenes live in the application layer).

``cellnet.scene`` *is* that module (the same object), so existing code that reads or patches
its names keeps working.
"""
import sys

from .app import scene as _scene

sys.modules[__name__] = _scene
