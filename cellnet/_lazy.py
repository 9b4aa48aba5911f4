"""Lazy public names for the three packages: import a submodule only when a name is used."""
from importlib import import_module


def lazy_exports(package, public, namespace):
    """``__getattr__`` and ``__dir__`` for ``package`` exporting ``public`` (name -> submodule).

    A name is imported from ``package.<submodule>`` on first use and cached in ``namespace``
    (the package's ``globals()``), so ``import package`` itself stays cheap.
    """
    names = sorted(namespace.get("__all__", public))

    def __getattr__(name):
        module = public.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__():
        return names

    return __getattr__, __dir__
