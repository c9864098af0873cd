"""Hybrid techniques that ray-trace from the raster G-buffer (Embree on the CPU here), at a budget of rays per pixel."""
