"""Modal structure: tower first fore-aft mode coupled with one flap mode per blade.

Degrees of freedom per case: tower-top fore-aft displacement ``q_t`` [m] (positive downwind) and
the tip flap deflection ``q_f`` [m] of each blade (positive downwind, out of the coned rotor
plane). The blade mass moves with the tower top, so the modes couple through the mass matrix:

    m_f q_f'' + s_f n_x,i q_t''            = R_f,i
    M_t q_t''  + sum_i s_f n_x,i q_f,i''    = R_t

with the generalised flap mass m_f = int m phi^2 dr, s_f = int m phi dr and n_x,i the downwind
component of blade i's flap direction. The right-hand sides hold the generalised aerodynamic,
gravity and centrifugal forces minus structural damping and stiffness (flap stiffness grows
with the rotor speed squared: centrifugal stiffening). The derivative kernel of
:mod:`tlac_core.turbine.model` solves this 4 x 4 system per case by its Schur complement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tlac_core.turbine.aero import BladeElements
from tlac_core.turbine.definition import TurbineDefinition

__all__ = ["GRAVITY", "StructureConstants", "structure_constants"]

#: Standard gravity [m/s^2].
GRAVITY = 9.80665


@dataclass(frozen=True)
class StructureConstants:
    """Constants of the modal model derived from the turbine and its blade elements."""

    flap_mass: float  #: m_f = sum m phi^2 dr [kg]
    flap_coupling: float  #: s_f = sum m phi dr [kg]
    flap_stiffness: float  #: standstill k_f = m_f (2 pi f_f)^2 [N/m]
    flap_damping: float  #: c_f = 2 zeta_f sqrt(k_f m_f) [N s/m]
    flap_centrifugal: float  #: centrifugal stiffening per Omega^2 [kg]
    blade_static_moment: float  #: sum m (r - r_hub) dr [kg m]
    blade_mode_moment: float  #: sum m phi (r - r_hub) dr [kg m]
    blade_mode_radius_moment: float  #: sum m phi r dr [kg m]
    blade_root_inertia: float  #: sum m r (r - r_hub) dr (cone-centrifugal and in-plane inertia loads) [kg m^2]
    blade_mass: float  #: sum m dr [kg]
    blade_first_moment: float  #: sum m r dr (about the rotor centre) [kg m]
    tower_mass: float  #: M_t [kg]
    tower_stiffness: float  #: k_t = M_t (2 pi f_t)^2 [N/m]
    tower_damping: float  #: c_t [N s/m]
    tower_top_slope: float  #: phi'_t [1/m]
    tower_base_inertia: float  #: base moment of the modal inertia per unit top acceleration [kg m]
    rotor_height_above_top: float  #: [m]
    rna_mass: float  #: rotor + nacelle [kg]
    rna_gravity_moment: float  #: fore-aft moment of the rotor and nacelle weights about the tower axis [N m]
    rotor_downwind_of_tower: float  #: rotor centre downwind of the tower axis (negative: upwind) [m]
    inertia: float  #: rotor + generator inertia at the low-speed shaft [kg m^2]


def structure_constants(turbine: TurbineDefinition, el: BladeElements) -> StructureConstants:
    """Evaluate the modal constants on the element discretisation."""
    m, phi, r, dr, rh = el.mass, el.mode, el.r, el.dr, el.hub_radius
    b, t, rot = turbine.blade, turbine.tower, turbine.rotor
    m_f = float(np.sum(m * phi**2 * dr))
    k_f = m_f * (2 * math.pi * b.flap_frequency) ** 2
    k_t = t.modal_mass * (2 * math.pi * t.frequency) ** 2
    h_r = rot.hub_height - rot.tower_top_height
    x_rotor = -rot.overhang * math.cos(rot.tilt)
    return StructureConstants(
        flap_mass=m_f,
        flap_coupling=float(np.sum(m * phi * dr)),
        flap_stiffness=k_f,
        flap_damping=2 * b.flap_damping_ratio * math.sqrt(k_f * m_f),
        flap_centrifugal=b.flap_centrifugal_stiffness * m_f / _tip_normalised_mass(turbine),
        blade_static_moment=float(np.sum(m * (r - rh) * dr)),
        blade_mode_moment=float(np.sum(m * phi * (r - rh) * dr)),
        blade_mode_radius_moment=float(np.sum(m * phi * r * dr)),
        blade_root_inertia=float(np.sum(m * r * (r - rh) * dr)),
        blade_mass=float(np.sum(m * dr)),
        blade_first_moment=float(np.sum(m * r * dr)),
        tower_mass=t.modal_mass,
        tower_stiffness=k_t,
        tower_damping=2 * t.damping_ratio * math.sqrt(k_t * t.modal_mass),
        tower_top_slope=t.top_slope,
        tower_base_inertia=t.base_moment_inertia,
        rotor_height_above_top=h_r,
        rna_mass=rot.rotor_mass + rot.nacelle_mass,
        # the coned blades' mass centres sit sin(cone) cos(tilt) r upwind of the rotor centre
        rna_gravity_moment=GRAVITY * (rot.nacelle_mass * rot.nacelle_cog_downwind + rot.rotor_mass * x_rotor
                                      - 3 * math.sin(rot.cone) * math.cos(rot.tilt) * float(np.sum(m * r * dr))),
        rotor_downwind_of_tower=x_rotor,
        inertia=turbine.drivetrain.rotor_inertia + turbine.drivetrain.generator_inertia,
    )


def _tip_normalised_mass(turbine: TurbineDefinition) -> float:
    """Generalised flap mass on the definition's own stations (the file's stiffening refers to it)."""
    b = turbine.blade
    r = np.asarray(b.radius)
    return float(np.trapezoid(np.asarray(b.mass_per_length) * np.asarray(b.flap_mode_shape) ** 2, r))

