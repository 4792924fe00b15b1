"""armsynth engine: parts catalogs, designs, tasks, evaluation and synthesis.

`core` knows nothing of HTTP or databases; `service` and `worker` build on it.
"""
