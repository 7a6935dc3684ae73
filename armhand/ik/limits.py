r"""Limits of one IK step ``dq``: joint boxes with a step cap, and distance constraints.

**Joint limits as step bounds.** With the model's position limits ``q_lo <= q <= q_hi`` (on the
virtual model these include the virtual thumb joint's range) and a cap ``s`` on each joint's
step, the next configuration ``q + dq`` stays within the limits when

    clip(q_lo - q, -s, s) <= dq <= clip(q_hi - q, -s, s)

(all joints are revolute, ``nq = nv``, so ``q (+) dq = q + dq``). Clipping both sides into
``[-s, s]`` keeps the box non-empty even from a ``q`` outside its limits, which it then moves
back towards them by at most ``s``. The cap is the step's trust region: the tasks are
linearised, and a large step would leave the region where the linearisation holds.

**Distance constraints.** For each checked (robot geometry, obstacle) pair of a
:class:`robots.environment.Environment`, with signed distance ``d`` and its Jacobian row ``J_d``
(``dd/dq = -n^T J_p(a)``, the witness point's Jacobian on the normal, as pink and mink build it),
the first-order distance after the step stays above ``d_min``:

    d + J_d dq >= d_min + margin       i.e.   J_d dq >= d_min + margin - d.

``margin`` absorbs the linearisation error of one step (the IK re-checks the true distances).
With ``self_collision`` the robot's active self-collision pairs add rows of the same form, with
``J_d = n^T (J_p(b) - J_p(a))`` (:mod:`robots.self_distance`), after the environment's rows, and
their own smallest distance ``self_d_min`` (``d + J_d dq >= self_d_min + margin``): ``d_min``
to an obstacle is a safety distance against errors in its pose and shape, while the robot's
own geometry moves exactly with ``q``, so a pair needs only to stay apart.
The rows have a fixed count (one per checked pair, for persistent QPs of fixed size): a pair
farther than ``activation_distance`` is an inactive row, a zero row with the lower bound
``-inf``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array, as_nonnegative, as_positive

if TYPE_CHECKING:
    from robots.configuration import Configuration
    from robots.environment import Distance, Environment
    from robots.self_distance import SelfDistance

__all__ = ["JointLimits", "DistanceLimits", "DistanceRows", "arm_pairs", "finger_pairs"]


#: prefix of a self pair's second name in :meth:`DistanceLimits.keys`
SELF = "self:"
#: the values of :class:`DistanceLimits`' ``self_collision``
SELF_ROWS = (False, True, "arm", "wrist", "fingers")
#: the activation distance of the fingers' rows (``self_collision="fingers"``, m): a hand's
#: fingers lie within centimetres of each other in every grasp (the Allegro's at home: 89 of
#: its 150 such pairs within 10 cm), where :class:`DistanceLimits`' default would make every
#: pair a row of every step
FINGER_ACTIVATION = 0.02

#: the default bound of a fingertip's contact pairs (m): touching, entering by at most 1 mm
CONTACT_D_MIN = -0.001
#: the default margin of a fingertip's contact rows (m): their linearisation error, under a
#: pad's touching distance (0) less ``CONTACT_D_MIN``, so a pad still reaches the surface
CONTACT_MARGIN = 0.0002
#: the default smallest distance of two self-collision objects at a grasp (m): the IK's rows'
#: bound, and the self clearance the planner's approach motion starts from
GRASP_SELF_D_MIN = 0.001


@dataclass(frozen=True)
class JointLimits:
    """Joint position limits of the configuration's model as step bounds (module docstring).

    Attributes:
        max_step: the cap ``s`` on every joint's step (rad).
    """

    max_step: float = 0.3

    def __post_init__(self) -> None:
        as_positive("max_step", self.max_step)

    def bounds(self, configuration: Configuration) -> tuple[FloatArray, FloatArray]:
        """``(lower, upper)`` on ``dq`` (``nv`` each)."""
        model = configuration.model
        q = configuration.q
        s = self.max_step
        lo = np.clip(np.asarray(model.lowerPositionLimit) - q, -s, s)
        hi = np.clip(np.asarray(model.upperPositionLimit) - q, -s, s)
        return lo, hi


@dataclass(frozen=True)
class DistanceRows:
    """Distance constraints of one step: ``lower <= C dq`` (``upper`` is ``+inf``).

    Attributes:
        C: ``(m, nv)`` the active pairs' ``J_d`` (zero rows for inactive pairs).
        lower: ``(m,)`` ``d_min + margin - d`` for active pairs, ``-inf`` for inactive ones.
        upper: ``(m,)`` all ``+inf``.
        distances: ``(m,)`` the pairs' signed distances (``+inf`` where not computed).
        active: ``(m,)`` which rows constrain.
    """

    C: FloatArray
    lower: FloatArray
    upper: FloatArray
    distances: FloatArray
    active: NDArray[np.bool_]


def arm_pairs(configuration: Configuration, wrist: bool = False) -> list[tuple[str, str]]:
    """The active self-collision pairs (:func:`robots.self_distance.self_pairs`, in their
    order) of two bodies no finger joint moves: the base, the arm's links and the palm (each
    geometry fixed to the world or to a joint of an arm column,
    :attr:`robots.configuration.Configuration.arm_columns`; the palm rides on the last arm
    joint), so only the arm can move the pair apart. ``wrist``: only those of them with one
    body on the palm's own joint (the wrist folding onto the hand: the KUKA's link 5 against
    the palm), not the arm's links against each other."""
    from robots.self_distance import self_pairs

    model, gm = configuration.model, configuration.collision_model
    arm = set(configuration.arm_columns)
    carried = {
        str(o.name)
        for o in gm.geometryObjects
        if o.parentJoint == 0 or int(model.joints[int(o.parentJoint)].idx_v) in arm
    }
    palm_joint = int(model.frames[model.getFrameId(configuration.robot.palm_frame)].parentJoint)
    on_palm = {str(o.name) for o in gm.geometryObjects if int(o.parentJoint) == palm_joint}
    return [
        (a, b)
        for a, b in self_pairs(configuration)
        if a in carried and b in carried and (not wrist or (a in on_palm) != (b in on_palm))
    ]


def finger_pairs(configuration: Configuration) -> list[tuple[str, str]]:
    """The active self-collision pairs (:func:`robots.self_distance.self_pairs`, in their
    order) of two bodies on two different fingers other than the thumb: each geometry on a
    joint of one of :attr:`robots.arm_hand.ArmHand.fingers` ``[1:]`` that no other finger
    shares (its links and its fingertip; not the Barrett's knuckles, on the spread joint two
    fingers share), the two on different fingers (the Allegro's index against its middle
    finger: neighbours side by side, which a spread lets cross). The thumb's pairs are left
    to the check: it opposes the fingers, and in a pinch its distal link meets theirs."""
    from robots.self_distance import self_pairs

    model, gm = configuration.model, configuration.collision_model
    fingers = configuration.robot.fingers
    finger_of: dict[int, int] = {}
    for i, f in enumerate(fingers[1:]):
        for name in f.joints:
            shared = sum(name in g.joints for g in fingers) > 1  # the Barrett's spread "ab"
            if model.existJointName(name) and not shared:
                finger_of[int(model.getJointId(name))] = i
    owner = {str(o.name): finger_of.get(int(o.parentJoint)) for o in gm.geometryObjects}
    return [
        (a, b)
        for a, b in self_pairs(configuration)
        if owner[a] is not None and owner[b] is not None and owner[a] != owner[b]
    ]


class DistanceLimits:
    """Distance constraints ``d + J_d dq >= d_min + margin`` from an environment.

    Args:
        environment: the table and objects.
        d_min: the smallest distance allowed between a checked robot geometry and an obstacle.
        margin: added to ``d_min`` (and ``self_d_min``) in the linearised rows (module
            docstring).
        activation_distance: pairs farther than this do not constrain the step.
        self_collision: add the robot's active self-collision pairs as rows (keys
            ``(geometry_a, "self:" + geometry_b)``) and to :meth:`satisfied` (``True``); or
            ``"arm"``: only the pairs of two bodies the arm carries (its links and the palm;
            :func:`arm_pairs`) as rows, the fingers' pairs left to the caller's check
            (:meth:`self_satisfied`); ``"wrist"``: only those with one body on the palm's
            joint (the wrist folding onto the hand); ``"fingers"``: only the pairs of two
            bodies on two different fingers but the thumb (:func:`finger_pairs`), active
            within :data:`FINGER_ACTIVATION`.
        contact_d_min: the bound of the pairs flagged ``contact_link`` (a fingertip link's
            body against an object, :class:`robots.environment.Environment`; their rows add
            ``contact_margin``, not ``margin``): the default -1 mm lets it touch the object it
            grasps, entering it by at most the planner's penetration tolerance, where
            ``d_min`` would keep the fingertip itself off the surface.
        contact_margin: the margin of those pairs' rows (``contact_d_min + contact_margin``):
            small, as a pad on the surface lies only ``-contact_d_min`` above its bound, but
            not 0: a row binding exactly at the bound leaves the true distance a linearisation
            error below it, where :meth:`satisfied` fails and the step cannot move the pair out
            without moving the pad off its target: the solve stalls within every tolerance
            (``docs/benchmark_notes.md``, "The IK's contact rows and the fingers' rows").
        self_d_min: the smallest distance allowed between the two objects of an active
            self-collision pair.
        include_pads: the fingertip pads against the objects are rows too, held to
            ``contact_d_min`` (rolling pad contacts, :class:`armhand.ik.contact.PadContact`:
            the pad is the contact, so it may touch but not enter the object; with point
            contacts the pads are left out, the tip point being the contact).

    The row order (one per checked pair: ``keys``; the environment's pairs, then the self
    pairs) is fixed on the first call for each model (physical, virtual).
    """

    def __init__(
        self,
        environment: Environment,
        d_min: float = 0.005,
        margin: float = 0.002,
        activation_distance: float = 0.10,
        self_collision: bool | str = False,
        self_d_min: float = GRASP_SELF_D_MIN,
        contact_d_min: float = CONTACT_D_MIN,
        include_pads: bool = False,
        contact_margin: float = CONTACT_MARGIN,
    ) -> None:
        self.environment = environment
        self.include_pads = bool(include_pads)
        self.d_min = as_nonnegative("d_min", d_min)
        self.self_d_min = as_nonnegative("self_d_min", self_d_min)
        self.contact_d_min = float(as_array("contact_d_min", contact_d_min, ()))
        if not -0.01 <= self.contact_d_min <= self.d_min:
            raise InputError(
                "contact_d_min", f"expected a value in [-0.01, d_min] (m), got {contact_d_min!r}"
            )
        self.margin = as_nonnegative("margin", margin)
        self.contact_margin = as_nonnegative("contact_margin", contact_margin)
        self.activation_distance = as_positive("activation_distance", activation_distance)
        if self_collision not in SELF_ROWS:
            raise InputError(
                "self_collision",
                f"expected False, True, 'arm', 'wrist' or 'fingers', got {self_collision!r}",
            )
        self.self_collision = self_collision is True
        #: the subset of self pairs that are rows (``"arm"``, ``"wrist"``, ``"fingers"``)
        self.subset_rows: str | None = self_collision if isinstance(self_collision, str) else None
        self.arm_rows = self.subset_rows is not None
        self._keys: dict[bool, dict[tuple[str, str], int]] = {}
        self._arm: dict[bool, np.ndarray] = {}

    def keys(self, configuration: Configuration) -> dict[tuple[str, str], int]:
        """``(geometry, obstacle) -> row`` for the configuration's model."""
        v = configuration.virtual
        if v not in self._keys:
            from robots.self_distance import self_pairs

            keys = [(d.geometry, d.obstacle) for d in self.distances(configuration)]
            if self.self_collision:
                keys += [(a, SELF + b) for a, b in self_pairs(configuration)]
            elif self.arm_rows:
                pairs = self_pairs(configuration)
                keys += [(pairs[k][0], SELF + pairs[k][1]) for k in self._arm_subset(configuration)]
            self._keys[v] = {key: k for k, key in enumerate(keys)}
        return self._keys[v]

    def n_rows(self, configuration: Configuration) -> int:
        """Number of rows (checked pairs) for the configuration's model."""
        return len(self.keys(configuration))

    def distances(self, configuration: Configuration) -> list[Distance]:
        """Every checked pair's distance at ``configuration`` (coal, independent of the rows)."""
        return self.environment.distances(configuration, include_pads=self.include_pads)

    def rows(self, configuration: Configuration) -> DistanceRows:
        """The step's rows at ``configuration`` (module docstring)."""
        keys = self.keys(configuration)
        m, nv = len(keys), configuration.nv
        C = np.zeros((m, nv))
        lower = np.full(m, -np.inf)
        dist = np.full(m, np.inf)
        env = self.environment
        for d in env.distances(configuration, self.activation_distance, self.include_pads):
            k = keys[(d.geometry, d.obstacle)]
            C[k] = d.jacobian
            lower[k] = self.bound(d) + self.row_margin(d) - d.distance
            dist[k] = d.distance
        if self.self_collision or self.arm_rows:
            subset = self._arm_subset(configuration) if self.arm_rows else None
            near = FINGER_ACTIVATION if self.subset_rows == "fingers" else self.activation_distance
            for e in self._self(configuration, near, subset):
                row = keys.get((e.geometry_a, SELF + e.geometry_b))
                if row is None:
                    continue  # a finger's pair: checked, not a row (arm_rows)
                C[row] = e.jacobian
                lower[row] = self.self_d_min + self.margin - e.distance
                dist[row] = e.distance
        return DistanceRows(C, lower, np.full(m, np.inf), dist, np.isfinite(lower))

    def row_margin(self, distance: Distance) -> float:
        """The margin of this pair's row: ``contact_margin`` for a fingertip link against an
        object, else ``margin``."""
        return self.contact_margin if distance.contact_link else self.margin

    def bound(self, distance: Distance) -> float:
        """The smallest distance allowed for this pair: ``contact_d_min`` for a fingertip
        link against an object, else ``d_min``."""
        return self.contact_d_min if distance.contact_link else self.d_min

    def satisfied(self, configuration: Configuration, tol: float = 1e-9) -> bool:
        """True when every robot-obstacle pair is at least ``d_min - tol`` apart and (with
        ``self_collision``) every self pair ``self_d_min - tol`` (coal)."""
        # pairs the broad phase puts beyond d_min are farther than d_min (no coal call needed)
        near = self.environment.distances(configuration, self.d_min, self.include_pads)
        if not all(d.distance >= self.bound(d) - tol for d in near):
            return False
        return not self.self_collision or self.self_satisfied(configuration, tol)

    def self_satisfied(self, configuration: Configuration, tol: float = 1e-9) -> bool:
        """True when every active self-collision pair is at least ``self_d_min - tol`` apart
        (coal; whether or not ``self_collision`` makes them rows)."""
        own = self._self(configuration, self.self_d_min)
        return all(e.distance >= self.self_d_min - tol for e in own)

    def _self(
        self, configuration: Configuration, max_distance: float, subset: np.ndarray | None = None
    ) -> list[SelfDistance]:
        from robots.self_distance import self_distances

        return self_distances(configuration, max_distance, self.environment.tolerance,
                              subset=subset)  # fmt: skip

    def _row_pairs(self, configuration: Configuration) -> list[tuple[str, str]]:
        """The self pairs that are rows in the ``subset_rows`` mode."""
        if self.subset_rows == "fingers":
            return finger_pairs(configuration)
        return arm_pairs(configuration, self.subset_rows == "wrist")

    def _arm_subset(self, configuration: Configuration) -> np.ndarray:
        """Indices into :func:`robots.self_distance.self_pairs` of the row pairs
        (:meth:`_row_pairs`)."""
        v = configuration.virtual
        if v not in self._arm:
            from robots.self_distance import self_pairs

            arm = set(self._row_pairs(configuration))
            self._arm[v] = np.array([k for k, p in enumerate(self_pairs(configuration))
                                     if p in arm], dtype=np.intp)  # fmt: skip
        return self._arm[v]

    def min_distances(self, configuration: Configuration) -> dict[str, float]:
        """Obstacle name -> the smallest distance of any checked robot geometry to it, and
        (``self_collision``) ``"self"`` -> the smallest distance of any active self pair."""
        out: dict[str, float] = {}
        for d in self.distances(configuration):
            if d.contact_link:
                continue  # held to its own bound, like the pads (class docstring)
            out[d.obstacle] = min(out.get(d.obstacle, np.inf), d.distance)
        if self.self_collision:
            out["self"] = min(
                (e.distance for e in self._self(configuration, np.inf)), default=np.inf
            )
        return out
