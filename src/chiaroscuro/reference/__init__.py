"""Independent CPU references: the ground truth the tests and the gallery check the renderer against.

Nothing here imports chiaroscuro's camera, projection, shading, CSG or GPU
code: rays are generated from (eye, target, up, fov) by hand, intersections
are analytic or cast with embree, Booleans come from manifold3d, and shading
re-evaluates the documented formulas in numpy.  Only plain data (meshes,
transforms, light and material fields) is read from chiaroscuro objects.

- `raycast`: camera rays, analytic intersections, embree mesh casts, silhouette bands;
- `shading`: numpy Blinn-Phong, sRGB, texture sampling;
- `fresnel`: the exact dielectric reflectance and transmittance, Schlick's approximation, Material's weights;
- `shadows`: light visibility of the visible points by embree ray casts;
- `csg`: the exact Boolean (manifold3d) of a CSG tree, ray cast;
- `surface`: height-mapped planes (the real geometry of normal, bump, parallax and distance maps), their
  exact per-pixel hits and depth-buffer values, sum-of-sines height fields with exact gradients.
"""
