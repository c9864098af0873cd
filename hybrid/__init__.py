"""hybrid: real-time shadows and ambient occlusion, measured against ray-traced truth."""

__version__ = "0.1.0"
