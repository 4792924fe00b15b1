"""The jobs layer: the jobs table and its event log, the job status, and every named
query on them (enqueue with idempotency, claim, heartbeat, finish, hand back, cancel,
reap, page, get). The API (`service`) and the workers (`worker`) both use it; neither
imports the other."""
