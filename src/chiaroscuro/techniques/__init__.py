"""One subpackage per chapter of the lecture; each hands the core one record, its TECHNIQUE
(render/registry.py).  RECORDS is the one central list: adding a technique is a new folder plus
its line here.  Importing this package registers them, in this order (stage providers of one
order run in it)."""

from ..render import registry
from . import ambient, brdf, csg, environment, function_tables, multipass, npr, shadows, subsurface, surface

RECORDS = (shadows.TECHNIQUE, csg.TECHNIQUE, multipass.TECHNIQUE, environment.TECHNIQUE, npr.TECHNIQUE, ambient.TECHNIQUE,
           surface.TECHNIQUE, brdf.TECHNIQUE, function_tables.TECHNIQUE, subsurface.TECHNIQUE)

for _record in RECORDS:
    registry.register(_record)
