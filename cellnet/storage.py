"""Old import path of :mod:`cellnet.app.storage` (run storage lives in the application
layer).

``cellnet.storage`` *is* that module (the same object); ``cellnet.save_result`` and
``cellnet.load_result`` come from it.
"""
import sys

from .app import storage as _storage

sys.modules[__name__] = _storage
