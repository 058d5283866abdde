"""Sub-commands of the ``drake-runner`` CLI, one module each."""
