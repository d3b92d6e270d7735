"""The biaxial tumbler protocol shared by every model of the project.

One iteration is action **U** (rotation about ``z`` by ``theta_z``) followed by
action **W** (rotation about ``n2 = (sin G, 0, cos G)`` by ``theta_x``); ``G``
is the axis angle (90 degrees: ``n2 = x``).  Coordinates: ``y`` is vertical
(the free surface of the half-filled tumbler is ``y = 0``, the material fills
``y <= 0``), as in Zaman et al., Nat. Commun. 9, 3122 (2018).

Geometry of one action (axis ``a``, sense ``sigma`` = +1 for a right-handed
rotation about ``+a``, angle ``theta``):

* ``D = -sigma (y x a)``: the downstream end of the free surface (material
  sinks there); ``E = a x D``;
* bulk motion: rotation about ``a`` by ``sigma * t``;
* cut normal ``n = sin(theta) D + sigma cos(theta) E``; piece 0 is
  ``n . p > 0`` (rotation ``R``), piece 1 is ``n . p <= 0`` (``R`` followed by
  the half-turn about ``a``).  Piece 1 owns the cut.

With ``sense="paper"`` U turns about ``+z`` by ``-theta_z`` and W about
``+n2`` by ``+theta_x`` (the convention of Zaman et al., Nat. Commun. 9, 3122
(2018)); ``sense="right"`` makes both right-handed.

Packed float form
-----------------
:attr:`Protocol.packed` (a :class:`PackedActions`, computed once per protocol)
holds the float geometry of both actions as read-only arrays indexed by the
action (0 = U, 1 = W), for compiled kernels: ``axis``, ``downstream``,
``sigma_E`` (``sigma * E``), ``cut_normal`` (each (2, 3)), ``rotation`` and
``flipped`` (the matrices of pieces 0 and 1, each (2, 3, 3)), ``theta``
(radians, 0 for an identity action), ``sigma`` (+-1.0), ``identity`` (bool),
and the stacks ``geo = [axis, downstream, sigma_E, cut_normal]`` (2, 4, 3) and
``mats = [rotation, flipped]`` (2, 2, 3, 3).

>>> p = Protocol(57, 57)
>>> pk = p.packed
>>> pk.geo.shape, pk.mats.shape, pk.theta.shape
((2, 4, 3), (2, 2, 3, 3), (2,))
>>> bool(np.allclose(pk.mats[1, 0], p.actions[1].rotation)), pk.sigma.tolist()
(True, [-1.0, 1.0])
>>> p.packed is pk
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import numpy as np

from .angles import format_degrees, is_algebraic_text, parse_degrees, reduce_mod_180
from .exact_linalg import cross

__all__ = ["check_protocol", "Protocol", "Action", "PackedActions"]

SENSES = ("paper", "right")


@dataclass(frozen=True)
class Action:
    """Float geometry of one action (see module docstring).

    Attributes are numpy arrays of shape (3,) or (3, 3); ``identity`` is true
    for a zero angle (mod 180), in which case there is no cut.
    """

    name: str
    theta_deg: Fraction
    axis: np.ndarray
    sigma: int
    downstream: np.ndarray
    E: np.ndarray
    cut_normal: np.ndarray
    rotation: np.ndarray
    flipped: np.ndarray
    identity: bool
    #: normal of the cut's image, ``sin(theta) D - sigma cos(theta) E`` (the
    #: inverse map's pieces: piece 1's image is ``image_normal . q > 0``)
    image_normal: np.ndarray | None = None

    @property
    def theta(self) -> float:
        """Angle in radians (float)."""
        return math.radians(float(self.theta_deg))


@dataclass(frozen=True)
class ExactAction:
    """Exact geometry of one action over the protocol's field."""

    name: str
    theta_deg: Fraction
    axis: tuple
    sigma: int
    downstream: tuple
    E: tuple
    cut_normal: tuple
    rotation: tuple
    flipped: tuple
    identity: bool
    image_normal: tuple | None = None


@dataclass(frozen=True)
class PackedActions:
    """Float geometry of both actions as read-only arrays, first index the action (0 = U, 1 = W).

    See the module docstring ("Packed float form").  ``geo`` stacks
    ``[axis, downstream, sigma_E, cut_normal]`` per action (2, 4, 3); ``mats``
    stacks ``[rotation, flipped]`` (2, 2, 3, 3).
    """

    axis: np.ndarray
    downstream: np.ndarray
    sigma_E: np.ndarray
    cut_normal: np.ndarray
    rotation: np.ndarray
    flipped: np.ndarray
    theta: np.ndarray
    sigma: np.ndarray
    identity: np.ndarray
    geo: np.ndarray
    mats: np.ndarray

    @classmethod
    def from_actions(cls, actions) -> "PackedActions":
        def ro(a, dtype=np.float64):
            a = np.ascontiguousarray(np.array(a, dtype=dtype))
            a.flags.writeable = False
            return a

        axis = [a.axis for a in actions]
        down = [a.downstream for a in actions]
        sE = [a.sigma * a.E for a in actions]
        cut = [a.cut_normal for a in actions]
        rot = [a.rotation for a in actions]
        flp = [a.flipped for a in actions]
        return cls(axis=ro(axis), downstream=ro(down), sigma_E=ro(sE), cut_normal=ro(cut), rotation=ro(rot),
                   flipped=ro(flp), theta=ro([0.0 if a.identity else a.theta for a in actions]),
                   sigma=ro([float(a.sigma) for a in actions]),
                   identity=ro([bool(a.identity) for a in actions], np.bool_),
                   geo=ro([[axis[k], down[k], sE[k], cut[k]] for k in range(len(actions))]),
                   mats=ro([[rot[k], flp[k]] for k in range(len(actions))]))


def _rodrigues(axis, c, s, one, zero):
    """Rotation matrix (rows) about unit ``axis`` with cos ``c``, sin ``s``."""
    ax, ay, az = axis
    t = one - c
    return ((c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay),
            (t * ay * ax + s * az, c + t * ay * ay, t * ay * az - s * ax),
            (t * az * ax - s * ay, t * az * ay + s * ax, c + t * az * az))


def _halfturn_times(axis, R, one):
    """``(2 a a^T - I) R``."""
    H = [[2 * axis[i] * axis[j] - (one if i == j else 0 * one) for j in range(3)]
         for i in range(3)]
    return tuple(tuple(sum((H[i][k] * R[k][j] for k in range(3)), 0 * one)
                       for j in range(3)) for i in range(3))


class Protocol:
    """A biaxial protocol ``(theta_z, theta_x)`` with axis angle and sense.

    Parameters
    ----------
    theta_z, theta_x : int, float, str or Fraction
        Rotation angles in degrees (``57``, ``"57.5"``, ``"115/2"``); reduced
        modulo 180 degrees (a rotation by 180 degrees is the identity map).
    axis_angle : same types, default 90
        Angle ``G`` (degrees) of the second axis ``(sin G, 0, cos G)`` from
        ``z``; ``0 < G < 180``.
    sense : {"paper", "right"}
        ``"paper"``: U turns about ``+z`` by ``-theta_z`` and W about ``+n2`` by
        ``+theta_x`` (Zaman et al., Nat. Commun. 9, 3122 (2018)); ``"right"``:
        both actions right-handed about ``+z`` and ``+n2`` (Lynn et al. 2019).

    Examples
    --------
    >>> p = Protocol(57, 57)
    >>> p
    Protocol(57, 57)
    >>> p.field.N, p.field.degree
    (120, 16)
    >>> Protocol("115/2", 237).theta_x
    Fraction(57, 1)
    >>> Protocol(57, float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: theta_x must be a finite number of degrees (an integer, decimal or fraction such as 57, '57.5' or '115/2'), got nan
    """

    __slots__ = ("theta_z", "theta_x", "axis_angle", "sense", "__dict__")

    def __init__(self, theta_z, theta_x, axis_angle=90, sense: str = "paper"):
        labels = {}
        values = []
        for name, given in (("theta_z", theta_z), ("theta_x", theta_x), ("axis_angle", axis_angle)):
            v = parse_degrees(given, name)
            r = v if name == "axis_angle" else reduce_mod_180(v)
            if (is_algebraic_text(given) or type(given).__module__.startswith("sympy")) and r == v:
                labels[name] = str(given).strip()  # printed as written
            values.append(r)
        self.theta_z, self.theta_x, G = values
        if not 0 < G < 180:
            raise ValueError(f"axis_angle must be in the open range (0, 180) degrees, got {format_degrees(G)}")
        self.axis_angle = G
        if sense not in SENSES:
            raise ValueError(f"sense must be one of {SENSES}, got {sense!r}")
        self.sense = sense
        if labels:
            self.__dict__["_labels"] = labels

    def _text(self, name) -> str:
        """The angle as written (algebraic forms) or its exact reduced value."""
        label = self.__dict__.get("_labels", {}).get(name)
        return label if label is not None else format_degrees(getattr(self, name))

    @property
    def is_rational(self) -> bool:
        """True when every angle is a rational number of degrees (the cyclotomic fast path)."""
        return all(isinstance(v, Fraction) for v in (self.theta_z, self.theta_x, self.axis_angle))

    # -- identity -------------------------------------------------------------
    def _key(self):
        return (self.theta_z, self.theta_x, self.axis_angle, self.sense)

    def __eq__(self, other):
        return isinstance(other, Protocol) and self._key() == other._key()

    def __hash__(self):
        # cached: hashing the Fraction angles costs microseconds, and protocols key caches
        h = self.__dict__.get("_hash")
        if h is None:
            h = self.__dict__["_hash"] = hash(self._key())
        return h

    def __reduce__(self):
        if "_labels" in self.__dict__:
            return (Protocol, (self._text("theta_z"), self._text("theta_x"), self._text("axis_angle"),
                               self.sense))
        return (Protocol, (self.theta_z, self.theta_x, self.axis_angle, self.sense))

    def __repr__(self):
        extra = ""
        if self.axis_angle != 90:
            extra += f", axis_angle={self._text('axis_angle')!r}"
        if self.sense != "paper":
            extra += f", sense={self.sense!r}"
        tz, tx = self._text("theta_z"), self._text("theta_x")
        tz = tz if "/" not in tz and "(" not in tz else repr(tz)
        tx = tx if "/" not in tx and "(" not in tx else repr(tx)
        return f"Protocol({tz}, {tx}{extra})"

    def to_dict(self) -> dict:
        """JSON-friendly description (angles as exact strings, as written for
        algebraic forms, and floats in degrees)."""
        return {
            "theta_z": self._text("theta_z"),
            "theta_x": self._text("theta_x"),
            "axis_angle": self._text("axis_angle"),
            "sense": self.sense,
            "theta_z_deg": float(self.theta_z),
            "theta_x_deg": float(self.theta_x),
            "axis_angle_deg": float(self.axis_angle),
        }

    @property
    def sigmas(self) -> tuple[int, int]:
        """Senses ``(sigma_U, sigma_W)``: +1 right-handed about +z, +n2."""
        return (-1, 1) if self.sense == "paper" else (1, 1)

    @property
    def second_axis(self) -> np.ndarray:
        G = math.radians(float(self.axis_angle))
        if self.axis_angle == 90:
            return np.array([1.0, 0.0, 0.0])
        return np.array([math.sin(G), 0.0, math.cos(G)])

    # -- exact field ----------------------------------------------------------
    @cached_property
    def field(self):
        """The number field holding every matrix entry of the map: the real
        cyclotomic field of the angles when they are rational degrees, else the
        field generated over it by the cosines and sines of the algebraic angles
        (:func:`pwi_geom.field.field_for_angles`)."""
        from .field import field_for_angles

        return field_for_angles(self.theta_z, self.theta_x, self.axis_angle)

    def _angles(self):
        return ((self.theta_z, self.sigmas[0]), (self.theta_x, self.sigmas[1]))

    @cached_property
    def exact_actions(self) -> tuple[ExactAction, ExactAction]:
        """Exact geometry of U and W over :attr:`field`."""
        K = self.field
        one, zero = K.one, K.zero
        axes = ((zero, zero, one), (K.sin_deg(self.axis_angle), zero, K.cos_deg(self.axis_angle)))
        out = []
        for name, (theta, sigma), a in zip("UW", self._angles(), axes):
            y = (zero, one, zero)
            ya = cross(y, a)
            D = tuple(-sigma * v for v in ya)
            E = cross(a, D)
            st, ct = K.sin_deg(theta), K.cos_deg(theta)
            n = tuple(st * D[i] + sigma * ct * E[i] for i in range(3))
            m = tuple(st * D[i] - sigma * ct * E[i] for i in range(3))
            R = _rodrigues(a, ct, sigma * st, one, zero)
            F = _halfturn_times(a, R, one)
            out.append(ExactAction(name, theta, a, sigma, D, E, n, R, F, theta == 0, m))
        return tuple(out)

    @cached_property
    def actions(self) -> tuple[Action, Action]:
        """Float geometry of U and W (certified to within a few ulps)."""
        out = []
        for ex in self.exact_actions:
            arr = lambda t: np.array([[float(x) for x in row] for row in t]) if isinstance(t[0], tuple) \
                else np.array([float(x) for x in t])
            out.append(Action(ex.name, ex.theta_deg, arr(ex.axis), ex.sigma, arr(ex.downstream),
                              arr(ex.E), arr(ex.cut_normal), arr(ex.rotation), arr(ex.flipped),
                              ex.identity, arr(ex.image_normal)))
        return tuple(out)

    @cached_property
    def packed(self) -> PackedActions:
        """The float geometry of both actions packed for kernels (see the module docstring)."""
        return PackedActions.from_actions(self.actions)

    @cached_property
    def mirror_z_protocol(self) -> "Protocol":
        """Protocol conjugate by mirroring z (orthogonal axes): ``(tz, 180 - tx)``."""
        return Protocol(self.theta_z, reduce_mod_180(180 - self.theta_x), self.axis_angle, self.sense)

    @cached_property
    def mirror_x_protocol(self) -> "Protocol":
        """Protocol conjugate by mirroring x (orthogonal axes): ``(180 - tz, tx)``."""
        return Protocol(reduce_mod_180(180 - self.theta_z), self.theta_x, self.axis_angle, self.sense)


def check_protocol(protocol, name: str = "protocol") -> "Protocol":
    """``protocol`` if it is a :class:`Protocol`, else ``TypeError`` naming
    ``name`` (the one check every package of the project uses).

    >>> check_protocol("57,57")
    Traceback (most recent call last):
    ...
    TypeError: protocol must be a pwi_geom.Protocol (for example Protocol(57, 57)), got str '57,57'
    """
    if not isinstance(protocol, Protocol):
        hint = (" (the maps take the points first: forward(points, protocol, n))"
                if isinstance(protocol, (np.ndarray, list, tuple)) else "")
        shown = f" {protocol!r}"[:60] if protocol is None or isinstance(protocol, (str, int, float)) else ""
        raise TypeError(f"{name} must be a pwi_geom.Protocol (for example Protocol(57, 57)), "
                        f"got {type(protocol).__name__}{shown}{hint}")
    return protocol
