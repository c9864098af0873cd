"""Screen-space ambient occlusion: the family's passes and options (``family``), SSAO, HBAO and GTAO."""
