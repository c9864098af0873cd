"""Cone tracing in a scene approximation (the seed's hybrid techniques): distance-field shadows and AO, voxel cone-traced AO."""
