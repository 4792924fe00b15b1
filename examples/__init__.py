"""The example tasks and the script that writes them (``python -m examples.generate``)."""
