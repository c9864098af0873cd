"""The raster side shared by techniques: the headless GL context, the shader loader, the G-buffer, light-space frusta."""
