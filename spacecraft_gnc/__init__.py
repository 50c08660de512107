"""Glue for the spacecraft_gnc suite: the ``gnc`` CLI, recorder, bag reading, plots, process helpers."""
