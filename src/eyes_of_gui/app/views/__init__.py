"""The window's panels: frame views, readout, controls, connection and PID (GUI thread).

A view shows what it is given and asks for commands by signals; it never imports the window
or the session. A new panel goes here, and is placed in a dock by ``window.main_window``.
"""
