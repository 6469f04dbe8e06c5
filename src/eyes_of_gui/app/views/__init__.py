"""The window's panels: frame views, readout, controls, connection and PID (GUI thread).

A view shows what it is given and asks for commands by signals; it imports neither the window
nor the session. A new panel goes here, and gets its dock in ``window.main_window``.
"""
