"""Objects to grasp: ONE type, :class:`ObjectModel`, for meshes, point clouds and built-in shapes.

Design (one home per concept). Everything that handles an object (quality's grasp sampling,
``robots.Environment``'s coal geometry, the viewer, the planner) takes an :class:`ObjectModel`:

* :mod:`.model`: :class:`ObjectModel` (points, faces or none, outward normals, the mesh's outward
  side, area-weighted surface sampling, coal geometry (``coal_geometry``: the convex hull or
  the mesh; the built-in shapes' exact ``coal.Box``/``Sphere``/``Cylinder``/``Ellipsoid``),
  pose ``object_in_base`` and placements: ``transformed``, ``translated``, ``resting_at``,
  ``placed(x, y, yaw)`` upright on the table);
* :mod:`.shapes`: the built-in shapes, :class:`Box`, :class:`Sphere`, :class:`Cylinder` (a can),
  :class:`Ellipsoid`, as SUBCLASSES of :class:`ObjectModel` (so they are the one type: a mesh
  for coal and the viewer, plus exact surface sampling with exact normals), and :func:`mug`;
  ``quality.Box`` etc. are these classes (re-exported), not twins;
* :mod:`.normals`: PCA normals of raw clouds over k nearest neighbours, oriented outward by
  propagation over the neighbour graph (Hoppe et al. 1992);
* :mod:`.io`: :func:`load_object` (PLY, OBJ, STL, ... via trimesh; clouds from PLY, NPY, XYZ/TXT/
  CSV) and :func:`write_ply`; :mod:`.meshing`: the built-in meshes;
* :mod:`.catalogue`: the named objects: :data:`BUILTIN_OBJECTS` (the thesis' apple, speaker,
  bottle and cup of Fig. 5.7, and box, can, sphere, ellipsoid, mug), :func:`builtin_object`,
  :func:`resolve_object` (a built-in, a YCB scan of the shared data, or a file) and
  :func:`describe_objects` (a listing).

Normal convention: normals stored on an object point OUT; :meth:`ObjectModel.sample` returns the
CONTACT normal, INTO the object (the finger's push direction, as quality and the IK take it).
"""

from armhand.core.objects.catalogue import (
    BUILTIN_OBJECTS,
    builtin_object,
    describe_objects,
    resolve_object,
)
from armhand.core.objects.io import (
    CLOUD_SUFFIXES,
    MESH_SUFFIXES,
    load_object,
    write_ply,
)
from armhand.core.objects.model import (
    FLAT_TOLERANCE,
    MESH_ORIENTATIONS,
    MIN_CLOUD_POINTS,
    MIN_OBJECT_SIZE,
    ObjectModel,
    check_spread,
)
from armhand.core.objects.normals import ORIENTATIONS, estimate_normals
from armhand.core.objects.shapes import Box, Cylinder, Ellipsoid, Primitive, Sphere, mug

__all__ = [
    "ObjectModel",
    "Primitive",
    "Box",
    "Sphere",
    "Cylinder",
    "Ellipsoid",
    "mug",
    "BUILTIN_OBJECTS",
    "builtin_object",
    "resolve_object",
    "describe_objects",
    "load_object",
    "write_ply",
    "estimate_normals",
    "MESH_SUFFIXES",
    "CLOUD_SUFFIXES",
    "MIN_CLOUD_POINTS",
    "MIN_OBJECT_SIZE",
    "FLAT_TOLERANCE",
    "check_spread",
    "MESH_ORIENTATIONS",
    "ORIENTATIONS",
]
