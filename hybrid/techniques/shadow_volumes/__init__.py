"""Stencil shadow volumes (Crow 1977; Heidmann 1991; Everitt & Kilgard 2002): silhouettes and the volume count."""
