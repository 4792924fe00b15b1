"""Worker processes: claim design jobs from the queue and run the engine."""
