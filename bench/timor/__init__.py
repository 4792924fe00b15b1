"""armsynth beside timor-python (`python -m bench.timor`); `peer.py` and `offline.py`
run in Timor's environment."""
