"""Benchmarks of synthesis speed and design quality (``python -m bench``)."""
