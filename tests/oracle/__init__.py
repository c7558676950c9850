"""The test oracle: the original object engine of the closed loop, in plain Python.

This is the second implementation the project keeps only to test the first: the compiled
kernel (``vsatctl.sim.kernel.step``) must equal it bit for bit.  The files are the object engine
as it was before the step was defined once (``sim/engine.py`` with ``plant/*.advance`` and
``control/*.step``), unchanged except for their imports and the stroke added to the result.

FROZEN at its current features (README.md here): a new kernel block is tested by its
properties and by the fixed-point/C equality, not by a third copy in this package; no code
under ``src/`` imports it.
"""
