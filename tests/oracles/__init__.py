"""Oracles: tools our users use (HEBI's SDK, MuJoCo, urdfdom), driven by the tests."""
