"""Optical-flow algorithms of the Eyes OF platform (numpy only, no Qt).

The paper's simplified Srinivasan image-interpolation method (eqs. 1-14) for one pair
(``estimate_flow``), many pairs (``estimate_flow_batch``), in the microcontroller's integer
arithmetic (``estimate_flow_fixed``) and pixel by pixel during sensor readout
(``StreamingFlow``); a refined, iterated variant (``method="refined"``); and the stereo fusion of
the two cameras (``fuse_stereo``). Sign convention everywhere: +dx = image content moved toward
increasing column index, +dy = toward increasing row index, in pixels. ``docs/flow.md`` has the
equations, thresholds and fixed-point format.
"""

from eyes_of_gui.flow.batch import estimate_flow_batch
from eyes_of_gui.flow.degeneracy import APERTURE_MIN_EIGEN_RATIO, REASONS
from eyes_of_gui.flow.estimate import METHODS, estimate_flow
from eyes_of_gui.flow.fixed import FIXED_SCALE, FIXED_SHIFT, FixedFlow, estimate_flow_fixed
from eyes_of_gui.flow.fusion import StereoFlow, fuse_stereo
from eyes_of_gui.flow.result import BatchFlow, FlowEstimate
from eyes_of_gui.flow.streaming import StreamingFlow

__all__ = [
    "APERTURE_MIN_EIGEN_RATIO",
    "FIXED_SCALE",
    "FIXED_SHIFT",
    "METHODS",
    "REASONS",
    "BatchFlow",
    "FixedFlow",
    "FlowEstimate",
    "StereoFlow",
    "StreamingFlow",
    "estimate_flow",
    "estimate_flow_batch",
    "estimate_flow_fixed",
    "fuse_stereo",
]
