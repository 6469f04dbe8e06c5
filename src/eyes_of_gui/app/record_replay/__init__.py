"""The window's side of recordings: record, replay (bar and player), export, and replay mode's
Analysis tab (GUI thread).

The files and the players are ``eyes_of_gui.recording``'s; here they are started, stopped and
shown. ``recording_job`` runs a long pass over a file on a named worker thread.
"""
