"""The main window: composition, menus and actions, what is remembered, the help texts."""
