"""Structural modes as results: the beam finite elements against analytic results, and the DTU
10 MW tower and blade modes recomputed from the definition's structural tables against the
published frequencies and against the definition's modal fields."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tlac_core.schema import ConfigError
from tlac_core.turbine.beam_modes import TipBody, blade_modal_data, cantilever_modes, tower_modal_data

EI, M, LENGTH = 2.0e11, 500.0, 80.0  # a uniform cantilever [N m^2], [kg/m], [m]


def _uniform(**kw):
    z = np.array([0.0, LENGTH])
    return cantilever_modes(z, [EI, EI], [M, M], **kw)


def test_uniform_cantilever_against_the_analytic_frequencies():
    """f_k = beta_k^2 sqrt(EI / (m L^4)) / (2 pi) with beta_1 L = 1.8751, beta_2 L = 4.6941,
    beta_3 L = 7.8548 (clamped-free Euler-Bernoulli beam)."""
    modes = _uniform(n_elements=40, n_modes=3)
    scale = math.sqrt(EI / (M * LENGTH**4)) / (2 * math.pi)
    np.testing.assert_allclose(modes.frequency, np.array([1.8751, 4.6941, 7.8548]) ** 2 * scale, rtol=2e-4)
    # the first mode shape: (cosh - cos) - sigma (sinh - sin), sigma = 0.734096, unit at the tip
    x = 1.8751 * modes.nodes / LENGTH
    shape = np.cosh(x) - np.cos(x) - 0.734096 * (np.sinh(x) - np.sin(x))
    np.testing.assert_allclose(modes.displacement[0], shape / shape[-1], atol=2e-4)


def test_cantilever_with_a_tip_mass_against_its_frequency_equation():
    """A point mass mu m L at the tip: 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0
    (e.g. Blevins, Formulas for Natural Frequency and Mode Shape, table 8-8)."""
    mu = 1.5
    beta = brentq(lambda b: 1 + math.cos(b) * math.cosh(b) + mu * b * (math.cos(b) * math.sinh(b)
                                                                       - math.sin(b) * math.cosh(b)), 0.5, 1.87)
    modes = _uniform(n_elements=40, n_modes=1, tip=TipBody(mu * M * LENGTH))
    assert modes.frequency[0] == pytest.approx(beta**2 * math.sqrt(EI / (M * LENGTH**4)) / (2 * math.pi), rel=1e-4)


def test_offset_tip_body_on_a_light_beam_is_a_spring_mass():
    """A mass d beyond the end of an (almost) massless beam on a rigid link: the flexibility at
    the mass is (L^3 / 3 + d L^2 + d^2 L) / EI, so f = sqrt(k / M) / (2 pi); a lateral offset a
    and an inertia J about the mass centre add rotary inertia and lower it."""
    mass, d = 2.0e5, 5.0
    z = np.array([0.0, LENGTH])
    light = [1.0, 1.0]  # 80 kg of beam under 200 t: shifts f by ~1e-4 (a quarter of it moves with the tip)
    modes = cantilever_modes(z, [EI, EI], light, n_elements=10, n_modes=1, tip=TipBody(mass, d))
    k = EI / (LENGTH**3 / 3 + d * LENGTH**2 + d * d * LENGTH)
    assert modes.frequency[0] == pytest.approx(math.sqrt(k / mass) / (2 * math.pi), rel=2e-4)
    heavier = cantilever_modes(z, [EI, EI], light, n_elements=10, n_modes=1,
                               tip=TipBody(mass, d, 3.0, 1e6))
    assert heavier.frequency[0] < modes.frequency[0]


@pytest.mark.parametrize("eta, expected", [(1.0, 3.6816), (2.0, 4.1373), (3.0, 4.7973)])
def test_rotating_uniform_cantilever_centrifugal_stiffening(eta, expected):
    """First flap mode of a uniform blade rotating about its root at the dimensionless speed
    eta = Omega sqrt(m L^4 / EI): omega sqrt(m L^4 / EI) = 3.6816, 4.1373, 4.7973 at eta = 1, 2, 3
    (3.5160 at rest; Hodges and Rutkowski 1981, AIAA J. 19(11), table 1; a Southwell coefficient
    falling from 1.19 to 1.18)."""
    scale = math.sqrt(M * LENGTH**4 / EI)
    spun = _uniform(n_elements=40, n_modes=1, rotor_speed=eta / scale)
    assert 2 * math.pi * spun.frequency[0] * scale == pytest.approx(expected, rel=5e-4)


def test_bad_beam_input_names_the_field():
    with pytest.raises(ConfigError, match="stations"):
        cantilever_modes([0.0, 10.0, 5.0], [1.0] * 3, [1.0] * 3)
    with pytest.raises(ConfigError, match="bending_stiffness"):
        cantilever_modes([0.0, 10.0], [1.0, 0.0], [1.0, 1.0])


def test_dtu10mw_tower_and_blade_modes_from_the_structural_data(turbine):
    """Tower first fore-aft 0.248 Hz and blade first flap 0.618-0.642 Hz at standstill
    (OpenFAST port of the DTU 10 MW, Campbell summary at 0 rpm; shared/reference/dtu10mw
    SOURCES.md; the blade range spans the rotor's backward, forward and collective flap modes,
    our isolated cantilever blade sits at the low end). Our finite elements on the HAWC2 st
    tables: within 4 % (tower) and inside the range widened by 2 % (blade)."""
    tower = tower_modal_data(turbine)
    assert tower.frequency == pytest.approx(0.248, rel=0.04)
    blade = blade_modal_data(turbine)
    assert 0.618 * 0.98 <= blade.frequency <= 0.642 * 1.02


def test_definition_modal_fields_are_the_finite_element_results(turbine):
    """The modal fields of the packaged definition are what beam_modes computes from its
    structural tables (0.1 %), so the model's tower and flap modes are results, not inputs."""
    tower, t = tower_modal_data(turbine), turbine.tower
    assert t.frequency == pytest.approx(tower.frequency, rel=1e-3)
    assert t.modal_mass == pytest.approx(tower.modal_mass, rel=1e-3)
    assert t.top_slope == pytest.approx(tower.top_slope, rel=1e-3)
    assert t.base_moment_inertia == pytest.approx(tower.base_moment_inertia, rel=1e-3)
    blade, b = blade_modal_data(turbine), turbine.blade
    assert b.flap_frequency == pytest.approx(blade.frequency, rel=1e-3)
    np.testing.assert_allclose(b.flap_mode_shape, np.interp(b.radius, blade.radius, blade.mode_shape), atol=1e-3)
    bs = turbine.blade_structure
    np.testing.assert_allclose(b.mass_per_length, np.interp(b.radius, bs.radius, bs.mass_per_length), rtol=1e-3)
    # the stiffening per generalised mass (the model rescales it to its own discretisation)
    m_def = np.trapezoid(np.asarray(b.mass_per_length) * np.asarray(b.flap_mode_shape) ** 2, b.radius)
    assert b.flap_centrifugal_stiffness / m_def == pytest.approx(
        blade.centrifugal_stiffness / blade.generalised_mass, rel=2e-3)
