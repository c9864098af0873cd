"""Soft shadows of area lights from a shadow map at the light's centre: a fixed PCF blur, and PCSS."""
