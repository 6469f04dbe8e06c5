"""The desktop app (PySide6 + pyqtgraph), by job (docs/app.md has the table of modules).

``session`` the link, the hand-over of its messages and the display timer; ``views`` the panels;
``plots`` the plots; ``recording`` record, replay and export; ``window`` the main window, its
menus and settings; here the command line, the start target and the look (``theme``). Everything
runs on the GUI thread but the link's reader and the workers each module names.
"""
