"""The armsynth HTTP API (FastAPI), and the ``armsynth`` command line's composition root."""
