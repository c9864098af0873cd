"""Mesh entries of a scene dict (the TOML layout) for the built-in scenes: a box, a sphere, a ground slab."""


def box(name, size, translate):
    return {"name": name, "shape": "box", "size": size, "translate": translate}


def sphere(name, radius, translate, subdivisions=4):
    return {"name": name, "shape": "sphere", "radius": radius, "translate": translate, "subdivisions": subdivisions}


def ground(extent, thickness=0.2):
    """A slab whose top face is the plane y = 0 (closed, unlike a quad: shadow volumes need closed casters)."""
    return box("ground", [extent, thickness, extent], [0, -thickness / 2, 0])
