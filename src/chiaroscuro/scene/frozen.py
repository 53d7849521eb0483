"""Read-only numpy arrays for the matrices and vectors a scene or camera keeps (transforms, velocities, views).

Caches hang on the scene's version, which only assignments bump; an array edited in place would leave
them stale, so what we hand out cannot be edited and says what to assign instead (issue #8).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


class FrozenArray(np.ndarray):
    """A read-only float64 array whose in-place edits raise InputError(hint); arithmetic on it, np.array()
    and .copy() give ordinary, writable arrays."""

    hint = "this array is read-only; assign a new one instead"

    def __array_finalize__(self, obj):
        self.hint = getattr(obj, "hint", FrozenArray.hint)  # views (obj.transform[:3, 3]) keep the hint

    def __setitem__(self, key, value):
        if not self.flags.writeable:
            raise InputError(self.hint)
        super().__setitem__(key, value)

    def __array_ufunc__(self, ufunc, method, *inputs, out=None, **kwargs):
        # In-place operators (obj.transform[:3, 3] += d) write through `out`: refuse them with the hint.
        if out is not None:
            if any(isinstance(o, FrozenArray) and not o.flags.writeable for o in out):
                raise InputError(self.hint)
            kwargs["out"] = tuple(o.view(np.ndarray) if isinstance(o, FrozenArray) else o for o in out)
        inputs = tuple(x.view(np.ndarray) if isinstance(x, FrozenArray) else x for x in inputs)
        return getattr(ufunc, method)(*inputs, **kwargs)

    def copy(self, order="C"):
        return np.array(self, order=order)


def frozen(value, hint: str) -> FrozenArray:
    """A read-only float64 copy of `value` (never a view of the caller's array, which they may edit later)."""
    array = np.array(value, dtype=np.float64).view(FrozenArray)
    array.hint = hint
    array.flags.writeable = False
    return array
