"""Old import path of :mod:`cellnet.app.cli`, the ``cellnet`` command (entry point
``cellnet.cli:main``; ``python -m cellnet.cli`` runs it too).

Imported, ``cellnet.cli`` *is* :mod:`cellnet.app.cli` (the same object).
"""
import sys

from .app import cli as _cli

if __name__ == "__main__":
    sys.exit(_cli.main())
sys.modules[__name__] = _cli
