"""auvcli — batch analysis of sliding-mode yaw control for the NPS AUV II.

The pipeline is trim -> linearize -> design -> simulate -> report; each stage is a
plain function from one immutable result object to the next.
"""

__version__ = "0.1.0"
