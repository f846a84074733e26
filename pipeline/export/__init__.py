"""The export stage: the most refined garment mesh -> garment.glb, garment.obj + .mtl, preview.png."""
