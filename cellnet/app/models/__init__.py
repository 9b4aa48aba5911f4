"""The adapters of the models: each module tells the application layer how to validate,
build, run, store, summarise and plot one model (see :mod:`cellnet.app.registry`)."""
