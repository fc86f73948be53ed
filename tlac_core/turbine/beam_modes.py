"""Natural modes of slender beams by Euler-Bernoulli finite elements: the tower and the blade.

The modal data of the reduced-order model (tower fore-aft mode with the rotor-nacelle assembly
on top, blade first flap mode) are results of this computation on the structural distributions
of the turbine definition (:class:`~tlac_core.turbine.definition.BladeStructure`,
:class:`~tlac_core.turbine.definition.TowerStructure`); :func:`tower_modal_data` and
:func:`blade_modal_data` give the values the definition's modal fields must hold.

Elements: two-node Hermite cubic beams (displacement and slope per node) with the stiffness,
consistent mass and axial-force (geometric) stiffness matrices of a uniform element (e.g. Cook et
al., *Concepts and Applications of Finite Element Analysis*, 4th ed., sections 2.4, 11.3, 18.4);
element properties are the distributions at the element mid-points. The beam is clamped at its
first node. A rigid body on the free end (the rotor-nacelle assembly on the tower) adds its mass,
static moment and inertia to the end node's displacement and slope. Centrifugal stiffening of a
rotating blade enters as the tension N(r) = Omega^2 int_r^R m(s) s ds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from tlac_core.schema import ConfigError

__all__ = ["TipBody", "BeamModes", "cantilever_modes", "rna_body", "tower_modal_data", "blade_modal_data",
           "TowerModalData", "BladeModalData"]


@dataclass(frozen=True)
class TipBody:
    """A rigid body fixed to the free end of the beam (bending in the x-z plane, axis along z)."""

    mass: float  #: [kg]
    offset_axial: float = 0.0  #: centre of mass beyond the end along the beam axis [m]
    offset_lateral: float = 0.0  #: centre of mass off the axis in the bending direction [m]
    inertia: float = 0.0  #: inertia about the centre of mass, about the axis normal to the bending plane [kg m^2]

    def mass_matrix(self) -> np.ndarray:
        """2 x 2 mass matrix on the end node's (displacement, slope): a body point at
        (lateral a, axial z) moves by w + z theta along the bending direction and -a theta
        along the axis."""
        m, z, a = self.mass, self.offset_axial, self.offset_lateral
        return np.array([[m, m * z], [m * z, m * (z * z + a * a) + self.inertia]])


@dataclass(frozen=True)
class BeamModes:
    """Natural modes of a cantilever, lowest first."""

    nodes: np.ndarray  #: node positions along the beam from the clamp [m], (n_nodes,)
    frequency: np.ndarray  #: natural frequencies [Hz], (n_modes,)
    displacement: np.ndarray  #: mode shapes, unit at the free end, (n_modes, n_nodes) [-]
    slope: np.ndarray  #: mode slopes d(shape)/dz, (n_modes, n_nodes) [1/m]
    mass_matrix: np.ndarray  #: assembled mass matrix of the free DOFs
    stiffness_matrix: np.ndarray  #: assembled (elastic + geometric) stiffness of the free DOFs

    def vector(self, k: int = 0) -> np.ndarray:
        """Mode k on the free DOFs (w_1, theta_1, ..., w_n, theta_n), unit end displacement."""
        v = np.empty(2 * (self.nodes.size - 1))
        v[0::2], v[1::2] = self.displacement[k, 1:], self.slope[k, 1:]
        return v


def _element_matrices(length: float, ei: float, m: float, n_axial: float):
    L = length
    k = ei / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                              [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    mm = m * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                 [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    kg = n_axial / (30 * L) * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L * L, -3 * L, -L * L],
                                        [-36, -3 * L, 36, -3 * L], [3 * L, -L * L, -3 * L, 4 * L * L]])
    return k + kg, mm


def cantilever_modes(
    stations, bending_stiffness, mass_per_length, *, n_elements: int = 120, tip: TipBody | None = None,
    rotor_speed: float = 0.0, axis_offset: float = 0.0, n_modes: int = 3,
) -> BeamModes:
    """Bending modes of a beam clamped at ``stations[0]``.

    ``stations`` [m] along the beam, with the distributions ``bending_stiffness`` EI [N m^2] and
    ``mass_per_length`` [kg/m] (linear between stations); ``n_elements`` equal elements; ``tip`` a
    rigid body on the free end. ``rotor_speed`` [rad/s] spins the beam about an axis normal to it
    at ``axis_offset`` [m] before ``stations[0]`` (a blade root at the hub radius): the centrifugal
    tension stiffens out-of-plane bending.
    """
    z = np.asarray(stations, float)
    ei_s, m_s = np.asarray(bending_stiffness, float), np.asarray(mass_per_length, float)
    if z.ndim != 1 or z.size < 2 or np.any(np.diff(z) < 0) or z[-1] <= z[0]:
        raise ConfigError("stations", z.tolist()[:5], "at least 2 non-decreasing positions spanning a length")
    if ei_s.shape != z.shape or m_s.shape != z.shape:
        raise ConfigError("bending_stiffness", (ei_s.shape, m_s.shape), f"one value per station ({z.size})")
    if np.any(ei_s <= 0) or np.any(m_s < 0):
        raise ConfigError("bending_stiffness", float(min(ei_s.min(), m_s.min())), "EI > 0 and m >= 0")
    if not 2 <= n_elements <= 2000:
        raise ConfigError("n_elements", n_elements, "2..2000")
    nodes = np.linspace(z[0], z[-1], n_elements + 1)
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    length = np.diff(nodes)
    ei, m = np.interp(mid, z, ei_s), np.interp(mid, z, m_s)
    # centrifugal tension at each element mid-point: the outboard mass times its radius
    radius = axis_offset + mid - z[0]
    outboard = np.cumsum((m * radius * length)[::-1])[::-1] - 0.5 * m * radius * length
    tension = rotor_speed**2 * outboard
    n_dof = 2 * nodes.size
    K, M = np.zeros((n_dof, n_dof)), np.zeros((n_dof, n_dof))
    for e in range(n_elements):
        ke, me = _element_matrices(length[e], ei[e], m[e], tension[e])
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
        M[2 * e:2 * e + 4, 2 * e:2 * e + 4] += me
    if tip is not None:
        M[-2:, -2:] += tip.mass_matrix()
    K, M = K[2:, 2:], M[2:, 2:]  # clamp the first node
    n_modes = min(n_modes, n_dof - 2)
    lam, vec = scipy.linalg.eigh(K, M, subset_by_index=[0, n_modes - 1])
    vec = vec / vec[-2]  # unit displacement at the free end
    disp = np.concatenate([np.zeros((n_modes, 1)), vec[0::2].T], axis=1)
    slope = np.concatenate([np.zeros((n_modes, 1)), vec[1::2].T], axis=1)
    return BeamModes(nodes, np.sqrt(np.maximum(lam, 0.0)) / (2 * math.pi), disp, slope, M, K)


@dataclass(frozen=True)
class TowerModalData:
    """First fore-aft tower mode with the rotor-nacelle assembly, as the model's Tower needs it."""

    frequency: float  #: [Hz]
    modal_mass: float  #: generalised mass per unit top displacement (tower and RNA) [kg]
    top_slope: float  #: mode slope at the top per unit top displacement [1/m]
    base_moment_inertia: float  #: base moment of the modal inertia forces per unit top acceleration [kg m]


@dataclass(frozen=True)
class BladeModalData:
    """First flap mode of the non-rotating blade, and its centrifugal stiffening."""

    frequency: float  #: standstill frequency [Hz]
    radius: np.ndarray  #: node distance from the rotor centre [m]
    mode_shape: np.ndarray  #: out-of-plane displacement, unit at the tip [-]
    centrifugal_stiffness: float  #: generalised geometric stiffness per rotor speed squared [kg]
    generalised_mass: float  #: int m phi^2 dr [kg]


def rna_body(turbine) -> TipBody:
    """The rotor and nacelle as one rigid body on the tower top, for fore-aft bending: masses at
    the rotor centre (overhang upwind along the tilted shaft, hub height) and the nacelle centre of
    mass; the rotor's diametral inertia J/2 (a rotor of three or more blades) and the nacelle's
    pitch inertia about their own centres."""
    rot, ts = turbine.rotor, turbine.tower_structure
    top = rot.tower_top_height
    parts = [  # (mass, downwind, height above the top)
        (rot.rotor_mass, -rot.overhang * math.cos(rot.tilt), rot.hub_height - top),
        (rot.nacelle_mass, rot.nacelle_cog_downwind, ts.nacelle_cog_height),
    ]
    mass = sum(p[0] for p in parts)
    x_c = sum(p[0] * p[1] for p in parts) / mass
    z_c = sum(p[0] * p[2] for p in parts) / mass
    inertia = (0.5 * turbine.drivetrain.rotor_inertia + ts.nacelle_pitch_inertia
               + sum(p[0] * ((p[1] - x_c) ** 2 + (p[2] - z_c) ** 2) for p in parts))
    return TipBody(mass, z_c, x_c, inertia)


def tower_modal_data(turbine, n_elements: int = 120) -> TowerModalData:
    """The first fore-aft mode of the definition's tower structure with the RNA on top."""
    ts = turbine.tower_structure
    if ts is None:
        raise ConfigError("tower_structure", None, "a [tower_structure] table (height, mass, EI)")
    modes = cantilever_modes(ts.height, ts.bending_stiffness, ts.mass_per_length, n_elements=n_elements,
                             tip=rna_body(turbine), n_modes=1)
    v = modes.vector(0)
    f = modes.mass_matrix @ v  # nodal inertia forces and moments per unit top acceleration
    z = modes.nodes[1:] - modes.nodes[0]
    return TowerModalData(
        frequency=float(modes.frequency[0]),
        modal_mass=float(v @ f),
        top_slope=float(modes.slope[0, -1]),
        base_moment_inertia=float(np.sum(f[0::2] * z) + np.sum(f[1::2])),
    )


def blade_modal_data(turbine, n_elements: int = 120) -> BladeModalData:
    """The first flap mode of the definition's blade structure (clamped at the hub radius,
    non-rotating) and its centrifugal stiffening phi^T K_G phi at 1 rad/s (cone neglected)."""
    bs = turbine.blade_structure
    if bs is None:
        raise ConfigError("blade_structure", None, "a [blade_structure] table (radius, mass, EI)")
    r = np.asarray(bs.radius)
    still = cantilever_modes(r, bs.flap_stiffness, bs.mass_per_length, n_elements=n_elements, n_modes=1)
    spun = cantilever_modes(r, bs.flap_stiffness, bs.mass_per_length, n_elements=n_elements, n_modes=1,
                            rotor_speed=1.0, axis_offset=r[0])
    v = still.vector(0)
    k_g = v @ (spun.stiffness_matrix - still.stiffness_matrix) @ v
    return BladeModalData(
        frequency=float(still.frequency[0]), radius=still.nodes, mode_shape=still.displacement[0],
        centrifugal_stiffness=float(k_g), generalised_mass=float(v @ still.mass_matrix @ v),
    )
