"""The live plots: flow, attitude and trajectory, their ring buffers, series maths and Qt-only
plot items (GUI thread). A new live plot goes in ``live_plots``."""
