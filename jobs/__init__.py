"""Job files -> one validated Job object, and the ``mukade`` command line that runs it."""
