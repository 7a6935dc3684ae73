"""Grasp quality: grasp matrices, force closure and the Ferrari-Canny Q (Chapter 3).

Conventions (thesis erratum 7): metres; INWARD unit normals (the direction the finger pushes);
torque about the grasp centre (default: the object's point-cloud centroid, else the contacts');
no torque scaling. Q is in newtons per unit normal force.

* :class:`Grasp`, :class:`Contact`: one definition of contacts, reused by planning;
* :func:`grasp_matrix`, :func:`grasp_matrices`, :func:`contact_grasp_matrix`: (3.5), (3.6);
* :func:`rank_test` (QT.1), :func:`socp_force_closure` (5.5), :func:`separating_direction`,
  :func:`is_force_closure`;
* :class:`WrenchSet`: closed-form support function of the exact wrench set (L-inf, L1);
* :func:`exact_quality`: exact Q with a certified bracket (the project's Q), on the compiled
  expanding-polytope kernel of :mod:`quality.epa` with scipy's Qhull as fallback;
  :func:`warm_up` loads that kernel (compiling and caching it on first use) ahead of time;
* :func:`cbf_quality`, :func:`cbf_terms`: the thesis' Algorithm 3.1 (an upper bound on Q);
* :func:`qhull_quality`: the Qhull-m baseline, inscribed and circumscribed;
* :func:`batch_quality`: many grasps at once (process pool);
* random grasps for tests and benchmarks: :func:`random_grasp`,
  :func:`random_force_closure_grasps` on any :class:`armhand.core.objects.ObjectModel` (meshes
  from :func:`armhand.core.objects.load_object`); the built-in shapes :class:`Box`,
  :class:`Sphere`, :class:`Cylinder`, :class:`Ellipsoid` are re-exported from there.
"""

from quality.batch import batch_quality
from quality.cbf import CBFTerms, cbf_quality, cbf_terms
from quality.contact import (
    CONTACT_MODELS,
    Contact,
    ContactModel,
    contact_frame,
    contact_frames,
    friction_cone_edges,
    in_friction_cone,
)
from quality.exact import DEFAULT_RTOL, exact_quality
from quality.force_closure import (
    ForceClosureResult,
    is_force_closure,
    rank_test,
    separating_direction,
    socp_force_closure,
)
from quality.grasp import Grasp
from quality.grasp_matrix import contact_grasp_matrix, grasp_matrices, grasp_matrix
from quality.kernel import KernelLoad, warm_up
from quality.qhull import primitive_wrenches, qhull_quality
from quality.result import Q_UNITS, QualityResult
from quality.shapes import (
    Box,
    Cylinder,
    Ellipsoid,
    Shape,
    Sphere,
    random_force_closure_grasps,
    random_grasp,
)
from quality.wrench_set import METRICS, Metric, WrenchSet

__all__ = [
    "Box",
    "CBFTerms",
    "CONTACT_MODELS",
    "Contact",
    "ContactModel",
    "Cylinder",
    "DEFAULT_RTOL",
    "Ellipsoid",
    "ForceClosureResult",
    "Grasp",
    "KernelLoad",
    "METRICS",
    "Metric",
    "Q_UNITS",
    "QualityResult",
    "Shape",
    "Sphere",
    "WrenchSet",
    "batch_quality",
    "cbf_quality",
    "cbf_terms",
    "contact_frame",
    "contact_frames",
    "contact_grasp_matrix",
    "exact_quality",
    "friction_cone_edges",
    "grasp_matrices",
    "grasp_matrix",
    "in_friction_cone",
    "is_force_closure",
    "primitive_wrenches",
    "qhull_quality",
    "random_force_closure_grasps",
    "random_grasp",
    "rank_test",
    "separating_direction",
    "socp_force_closure",
    "warm_up",
]
