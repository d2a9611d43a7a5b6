"""ssto-cli: guidance of an air-breathing single-stage-to-orbit ascent.

Implements the method of "Aerospace Plane Guidance Using Time-Scale Decomposition and
Feedback Linearization": the full-order minimum-fuel ascent (direct collocation), the
reduced-order solution on the slow manifold, and composite feedback guidance with
feedback-linearized fast controllers.
"""

__version__ = "0.1.0"
