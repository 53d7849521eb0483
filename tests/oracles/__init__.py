"""Independent CPU oracles for chiaroscuro's tests (DESIGN.md "Testing").

Nothing here imports chiaroscuro's camera, projection or shading code: rays
are generated from (eye, target, up, fov) by hand, intersections are analytic
or cast with embree, and shading re-evaluates the documented Blinn-Phong
formula in numpy.  Only plain data (light and material fields) is read from
chiaroscuro objects.
"""
