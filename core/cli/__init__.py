"""Engine commands of the ``armsynth`` command line (evaluate, design, catalog)."""
