"""Ray-traced truth at the G-buffer's own points (Embree through :mod:`reference`): receivers, hard shadows, AO, primary visibility.

The analysis owns the truth passes, one per light and one per AO definition
(:class:`hybrid.pipeline.analysis.GraphBuilder`); nothing here knows a technique.
"""
