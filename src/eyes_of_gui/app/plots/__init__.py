"""Plots: the live plots and their Qt-only items, and the Analysis tab's plot (GUI thread)."""
