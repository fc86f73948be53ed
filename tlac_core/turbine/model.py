"""The batched state derivative of the reduced-order turbine (all cases of a set at once).

State per case (see :class:`StateLayout`): rotor azimuth and speed (rigid drivetrain), tower-top
fore-aft displacement and velocity, tip flap deflection and velocity of each blade, collective
pitch angle and rate (second-order servo), and the two-stage Øye dynamic-inflow states of the
normal and tangential induced velocities of every element. The generator torque is an input:
its first-order lag is integrated exactly by the caller (it is far faster than the step).

Blade i sits at azimuth psi_i = phi + 2 pi (i - 1) / 3; a point at radius r along the coned
blade axis is at r e_b in the rotor frame (origin at the rotor centre), with
e_r = (cos psi sin tilt, -sin psi, cos psi cos tilt) (radial, in the rotor plane),
e_t = d e_r / d psi (direction of motion), e_x = (cos tilt, 0, -sin tilt) (shaft axis, downwind),
e_b = cos(cone) e_r - sin(cone) e_x (upwind cone), e_n = cos(cone) e_x + sin(cone) e_r (flap).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tlac_core.turbine import aero
from tlac_core.turbine.definition import TurbineDefinition
from tlac_core.turbine.sensors import CHANNELS
from tlac_core.turbine.structure import GRAVITY, structure_constants

__all__ = ["StateLayout", "Frames", "TurbineModel", "Evaluation"]

_BLADE_OFFSETS = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


class StateLayout:
    """Column indices of the state matrix (n_cases, n_states)."""

    AZIMUTH, OMEGA, TOWER_Q, TOWER_V = 0, 1, 2, 3
    FLAP_Q = slice(4, 7)
    FLAP_V = slice(7, 10)
    PITCH, PITCH_RATE = 10, 11
    INDUCTION = 12  #: start of the (4, 3, n_el) block: y_n, w_n, y_t, w_t

    def __init__(self, n_elements: int):
        self.n_elements = n_elements
        self.size = self.INDUCTION + 4 * 3 * n_elements

    def induction(self, x: np.ndarray) -> np.ndarray:
        """View (n, 4, 3, n_el) of the induction states."""
        return x[:, self.INDUCTION:].reshape(x.shape[0], 4, 3, self.n_elements)


class Frames(NamedTuple):
    """Unit vectors of each blade, components (x, y, z) each shaped (n, 3, 1)."""

    cos_psi: np.ndarray
    sin_psi: np.ndarray
    e_b: tuple
    e_n: tuple
    e_t: tuple


class Evaluation(NamedTuple):
    """A derivative evaluation: the state rate and what the load channels need."""

    dx: np.ndarray  #: state rate (n, n_states)
    blade_sums: np.ndarray  #: (n, 3, 6) sums over elements, see :data:`BLADE_SUMS`
    acc_flap: np.ndarray  #: tip flap acceleration (n, 3) [m/s^2]
    acc_tower: np.ndarray  #: tower-top acceleration (n,) [m/s^2]
    omega_dot: np.ndarray  #: rotor acceleration (n,) [rad/s^2]
    aero_torque: np.ndarray  #: (n,) [N m]
    rotor_force_x: np.ndarray  #: aerodynamic rotor force along ground x (n,) [N]
    aero_tilt: np.ndarray  #: aerodynamic moment about ground y at the rotor centre (n,) [N m]
    azimuth: np.ndarray  #: rotor azimuth of the evaluated states (n,) [rad]


#: Columns of ``Evaluation.blade_sums``: sums over a blade's elements of p_n dr, p_t dr,
#: p_n (r - r_hub) dr, p_t (r - r_hub) dr, p_n r dr, p_t r dr.
BLADE_SUMS = ("pn", "pt", "pn_root", "pt_root", "pn_r", "pt_r")

# indices into the packed constant vector of the kernel
(_CC, _SC, _CT, _ST, _RHO, _TIP, _HUB, _NB, _STEP, _PW, _PZ, _PMAXACC, _PMAXRATE, _PMIN, _PMAX,
 _MF, _SF, _KF, _CF, _KCF, _MT, _KT, _CT_D, _PHIT, _HR, _GRAV_M, _J, _MODE_R, _GRAV, _STEADY, _NPAR) = range(31)
_GEO_R, _GEO_DR, _GEO_CHORD, _GEO_TWIST, _GEO_MODE = range(5)


@aero.jit
def _pitch_servo(pitch, rate, ref, par):
    """Pitch acceleration of the second-order servo with acceleration, rate and angle limits."""
    acc = par[_PW] * par[_PW] * (ref - pitch) - 2.0 * par[_PZ] * par[_PW] * rate
    acc = min(max(acc, -par[_PMAXACC]), par[_PMAXACC])
    if (acc > 0 and (rate >= par[_PMAXRATE] or pitch >= par[_PMAX])) or (
            acc < 0 and (rate <= -par[_PMAXRATE] or pitch <= par[_PMIN])):
        acc = 0.0
    return acc


@aero.jit
def _pitch_servo_batch(x, ref, par, out):
    for c in range(x.shape[0]):
        out[c] = _pitch_servo(x[c, 10], x[c, 11], ref[c], par)


@aero.jit
def _derivative_kernel(x, pitch_ref, gen_torque, u, v, w, geo, cl, cd, par, dx, sums, acc_f, case_out, elem_out):
    """The state rate of every case (see TurbineModel.derivatives); fills the output arrays.

    ``elem_out`` (n, 3, n_el, 4) receives p_n, p_t, phi, aoa per element when it is not empty.
    """
    n, n_el = x.shape[0], geo.shape[1]
    cc, sc_, ct, st = par[_CC], par[_SC], par[_CT], par[_ST]
    rho, tip, hub, nb, step = par[_RHO], par[_TIP], par[_HUB], par[_NB], par[_STEP]
    keep = elem_out.shape[0] > 0
    vn_b = np.empty((3, n_el))
    vt_b = np.empty((3, n_el))
    vip_b = np.empty((3, n_el))
    nx, tx, ez, tz, bx, bz = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    r_f = np.empty(3)
    s = np.empty(6)
    i0 = 12
    for c in range(n):
        omega, q_t, v_t_top, pitch = x[c, 1], x[c, 2], x[c, 3], x[c, 10]
        sum_vn = 0.0
        sum_wn = 0.0
        for b in range(3):
            psi = x[c, 0] + 2.0 * math.pi * b / 3.0
            cp, sp = math.cos(psi), math.sin(psi)
            er = (cp * st, -sp, cp * ct)
            en = (cc * ct + sc_ * er[0], sc_ * er[1], -cc * st + sc_ * er[2])
            et = (-sp * st, -cp, -sp * ct)
            nx[b], tx[b], ez[b], tz[b] = en[0], et[0], en[2], et[2]
            bx[b], bz[b] = cc * er[0] - sc_ * ct, cc * er[2] + sc_ * st
            vf = x[c, 7 + b]
            for e in range(n_el):
                uu, vv, ww = u[c, b, e], v[c, b, e], w[c, b, e]
                wn = uu * en[0] + vv * en[1] + ww * en[2]
                wt = uu * et[0] + vv * et[1] + ww * et[2]
                vn = wn - v_t_top * en[0] - geo[_GEO_MODE, e] * vf
                vn_b[b, e] = vn
                vt_b[b, e] = omega * geo[_GEO_R, e] * cc - wt + v_t_top * et[0]
                vip_b[b, e] = math.sqrt(max(uu * uu + vv * vv + ww * ww - wn * wn, 0.0))
                sum_vn += vn
                sum_wn += x[c, i0 + (1 * 3 + b) * n_el + e]
        u0 = sum_vn / (3 * n_el)
        tau1 = aero.oye_time_constant(sum_wn / (3 * n_el) / max(u0, 1.0), u0, tip)
        steady = par[_STEADY] > 0.0  # pseudo-time constants of 1 s: one unit step relaxes fully
        torque = 0.0
        fx = 0.0
        tilt = 0.0
        for b in range(3):
            s[:] = 0.0
            s_mode = 0.0
            for e in range(n_el):
                j = i0 + b * n_el + e
                y_n, w_n = x[c, j], x[c, j + 3 * n_el]
                y_t, w_t = x[c, j + 6 * n_el], x[c, j + 9 * n_el]
                r, dr = geo[_GEO_R, e], geo[_GEO_DR, e]
                p_n, p_t, wqs_n, wqs_t, phi, aoa = aero.element_loads(
                    vn_b[b, e], vt_b[b, e], vip_b[b, e], w_n, w_t, pitch, geo[_GEO_TWIST, e],
                    geo[_GEO_CHORD, e], r, cl[e], cd[e], step, nb, tip, hub, rho)
                t1 = 1.0 if steady else tau1
                t2 = 1.0 if steady else (0.39 - 0.26 * (r / tip) ** 2) * tau1
                dx[c, j] = ((1.0 - aero.OYE_K) * wqs_n - y_n) / t1
                dx[c, j + 3 * n_el] = (y_n + aero.OYE_K * wqs_n - w_n) / t2
                dx[c, j + 6 * n_el] = ((1.0 - aero.OYE_K) * wqs_t - y_t) / t1
                dx[c, j + 9 * n_el] = (y_t + aero.OYE_K * wqs_t - w_t) / t2
                s[0] += p_n * dr
                s[1] += p_t * dr
                s[2] += p_n * (r - hub) * dr
                s[3] += p_t * (r - hub) * dr
                s[4] += p_n * r * dr
                s[5] += p_t * r * dr
                s_mode += p_n * geo[_GEO_MODE, e] * dr
                if keep:
                    elem_out[c, b, e, 0] = p_n
                    elem_out[c, b, e, 1] = p_t
                    elem_out[c, b, e, 2] = phi
                    elem_out[c, b, e, 3] = aoa
            for k in range(6):
                sums[c, b, k] = s[k]
            torque += cc * s[5]
            fx += s[0] * nx[b] + s[1] * tx[b]
            tilt += s[4] * (bz[b] * nx[b] - bx[b] * ez[b]) + s[5] * (bz[b] * tx[b] - bx[b] * tz[b])
            # generalised flap force: aero + gravity + cone centrifugal - damping - stiffness
            cos_psi = math.cos(x[c, 0] + 2.0 * math.pi * b / 3.0)
            g_n = par[_GRAV] * (cc * st - sc_ * cos_psi * ct)
            k_flap = par[_KF] + par[_KCF] * omega * omega
            r_f[b] = (s_mode + par[_SF] * g_n + omega * omega * cc * sc_ * par[_MODE_R]
                      - par[_CF] * x[c, 7 + b] - k_flap * x[c, 4 + b])
        phi_t = par[_PHIT]
        r_t = (fx * (1.0 + par[_HR] * phi_t) + (tilt + par[_GRAV_M]) * phi_t
               - par[_CT_D] * v_t_top - par[_KT] * q_t)
        # coupled tower-flap mass matrix (Schur complement)
        num, den = r_t, par[_MT]
        for b in range(3):
            a = par[_SF] * nx[b]
            num -= a * r_f[b] / par[_MF]
            den -= a * a / par[_MF]
        acc_t = num / den
        for b in range(3):
            acc_f[c, b] = (r_f[b] - par[_SF] * nx[b] * acc_t) / par[_MF]
        omega_dot = (torque - gen_torque[c]) / par[_J]
        rate = x[c, 11]
        acc_p = _pitch_servo(pitch, rate, pitch_ref[c], par)
        dx[c, 0] = omega
        dx[c, 1] = omega_dot
        dx[c, 2] = v_t_top
        dx[c, 3] = acc_t
        for b in range(3):
            dx[c, 4 + b] = x[c, 7 + b]
            dx[c, 7 + b] = acc_f[c, b]
        dx[c, 10] = rate
        dx[c, 11] = acc_p
        case_out[c, 0] = acc_t
        case_out[c, 1] = omega_dot
        case_out[c, 2] = torque
        case_out[c, 3] = fx
        case_out[c, 4] = tilt


class TurbineModel:
    """Batched reduced-order aero-elastic model of one turbine definition.

    ``n_elements`` blade elements per blade; ``air_density`` [kg/m^3].
    """

    def __init__(self, turbine: TurbineDefinition, n_elements: int = 18, air_density: float = 1.225):
        self.turbine = turbine
        self.rho = float(air_density)
        self.el = el = aero.discretise_blade(turbine, n_elements)
        self.sc = sc = structure_constants(turbine, el)  # StructureConstants
        self.layout = StateLayout(n_elements)
        rot, ps = turbine.rotor, turbine.pitch_servo
        self.cos_cone, self.sin_cone = math.cos(rot.cone), math.sin(rot.cone)
        self.cos_tilt, self.sin_tilt = math.cos(rot.tilt), math.sin(rot.tilt)
        self._geo = np.ascontiguousarray(np.stack([el.r, el.dr, el.chord, el.twist, el.mode]))
        par = np.zeros(_NPAR)
        par[[_CC, _SC, _CT, _ST]] = self.cos_cone, self.sin_cone, self.cos_tilt, self.sin_tilt
        par[[_RHO, _TIP, _HUB, _NB, _STEP]] = self.rho, el.tip_radius, el.hub_radius, el.n_blades, el.aoa_step
        par[[_PW, _PZ, _PMAXACC, _PMAXRATE, _PMIN, _PMAX]] = (
            2 * math.pi * ps.frequency, ps.damping_ratio, ps.max_acceleration, ps.max_rate, ps.min_angle,
            ps.max_angle)
        par[[_MF, _SF, _KF, _CF, _KCF]] = (
            sc.flap_mass, sc.flap_coupling, sc.flap_stiffness, sc.flap_damping, sc.flap_centrifugal)
        par[[_MT, _KT, _CT_D, _PHIT, _HR, _GRAV_M, _J, _MODE_R, _GRAV]] = (
            sc.tower_mass, sc.tower_stiffness, sc.tower_damping, sc.tower_top_slope, sc.rotor_height_above_top,
            sc.rna_gravity_moment, sc.inertia, sc.blade_mode_radius_moment, GRAVITY)
        self._par = par
        self._steady_par = par.copy()
        self._steady_par[_STEADY] = 1.0
        self._no_elem = np.empty((0, 0, 0, 0))

    @property
    def n_elements(self) -> int:
        return self.el.n

    # -- kinematics -------------------------------------------------------------------------
    def frames(self, azimuth: np.ndarray) -> Frames:
        """Blade unit vectors for rotor azimuth ``azimuth`` (n,) [rad]."""
        psi = azimuth[:, None] + _BLADE_OFFSETS
        c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
        cc, sc, ct, st = self.cos_cone, self.sin_cone, self.cos_tilt, self.sin_tilt
        e_r = (c * st, -s, c * ct)
        e_x = (ct, 0.0, -st)
        e_b = tuple(cc * r - sc * x for r, x in zip(e_r, e_x, strict=True))
        e_n = tuple(cc * x + sc * r for r, x in zip(e_r, e_x, strict=True))
        e_t = (-s * st, -c, -s * ct)
        return Frames(c[..., 0], s[..., 0], e_b, e_n, e_t)

    def element_positions(self, x: np.ndarray, frames: Frames | None = None) -> tuple[np.ndarray, ...]:
        """Element positions (x, y, z), each (n, 3, n_el), relative to the rotor centre [m]."""
        f = frames or self.frames(x[:, StateLayout.AZIMUTH])
        r = self.el.r
        dx = x[:, StateLayout.TOWER_Q, None, None] + self.el.mode * x[:, StateLayout.FLAP_Q, None] * f.e_n[0]
        return (f.e_b[0] * r + dx, f.e_b[1] * r, f.e_b[2] * r)

    # -- dynamics ---------------------------------------------------------------------------
    def derivatives(
        self,
        x: np.ndarray,
        pitch_ref: np.ndarray,
        generator_torque: np.ndarray,
        inflow: tuple[np.ndarray, np.ndarray, np.ndarray],
        element_out: np.ndarray | None = None,
        steady: bool = False,
    ) -> Evaluation:
        """State rate for states ``x`` (n, n_states), pitch demand [rad] (n,), generator torque at
        the low-speed shaft [N m] (n,) and the rotor-frame wind (u, v, w) at the element positions,
        each (n, 3, n_el) [m/s]. ``element_out`` (n, 3, n_el, 4), when given, receives p_n, p_t
        [N/m], inflow angle and angle of attack [rad] of every element. With ``steady`` the
        induction states relax with unit pseudo-time constants (for equilibrium iterations)."""
        n = x.shape[0]
        dx = np.empty_like(x)
        sums = np.empty((n, 3, 6))
        acc_f = np.empty((n, 3))
        case = np.empty((n, 5))
        u, v, w = (np.ascontiguousarray(a, dtype=np.float64) for a in inflow)
        _derivative_kernel(
            np.ascontiguousarray(x), np.asarray(pitch_ref, float), np.asarray(generator_torque, float),
            u, v, w, self._geo, self.el.cl_table, self.el.cd_table, self._steady_par if steady else self._par,
            dx, sums, acc_f, case,
            self._no_elem if element_out is None else element_out,
        )
        return Evaluation(dx, sums, acc_f, case[:, 0], case[:, 1], case[:, 2], case[:, 3], case[:, 4],
                          x[:, StateLayout.AZIMUTH].copy())

    # -- load channels ----------------------------------------------------------------------
    def channels(
        self, x: np.ndarray, ev: Evaluation, generator_torque: np.ndarray, pitch_ref: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Every channel of :mod:`tlac_core.turbine.sensors` for the evaluation ``ev`` at states
        ``x``, arrays (n,); per-blade channels as ``<name>_<blade>``.

        Blade-root moments by force summation: aerodynamic, gravity and cone-centrifugal loads,
        minus the inertia of the flap and tower motion and the centrifugal relief of the deflected
        blade. Shaft moments: the blade loads about the rotor centre transported with the rotor's
        in-plane force and weight to the main bearing. Tower-bottom moment: the rotor force at hub
        height, the rotor's aerodynamic tilt moment, the rotor and nacelle weights, the modal
        inertia of tower and blades, and the P-delta moment of the tower-top mass.
        """
        L, el, sc, t = self.layout, self.el, self.sc, self.turbine
        f, bs = self.frames(ev.azimuth), ev.blade_sums
        cc, sn, ct, st = self.cos_cone, self.sin_cone, self.cos_tilt, self.sin_tilt
        omega, q_t, q_f = x[:, L.OMEGA], x[:, L.TOWER_Q], x[:, L.FLAP_Q]
        om2 = (omega * omega)[:, None]
        nx = f.e_n[0][..., 0]
        g_n = GRAVITY * (cc * st - sn * f.cos_psi * ct)  # gravity per unit mass along the flap direction
        g_t = GRAVITY * f.sin_psi * ct  # ... along the direction of motion
        acc_f, acc_t, om_dot = ev.acc_flap, ev.acc_tower[:, None], ev.omega_dot[:, None]

        aero_n, aero_t = bs[..., 0], bs[..., 1]  # root shear forces (n, 3) [N]
        moop = (
            bs[..., 2] + sc.blade_static_moment * g_n
            + om2 * cc * sn * sc.blade_root_inertia - sc.blade_mode_moment * acc_f
            - sc.blade_static_moment * nx * acc_t - om2 * sc.blade_mode_radius_moment * q_f
        )
        mip = bs[..., 3] + sc.blade_static_moment * g_t - sc.blade_root_inertia * om_dot

        # moments about the rotor centre (root moment + hub radius x shear), in ground axes
        rh = el.hub_radius
        m_n = moop + rh * (aero_n + sc.blade_mass * g_n - sc.flap_coupling * acc_f)
        m_t = mip + rh * (aero_t + sc.blade_mass * g_t - sc.blade_first_moment * om_dot)
        eb, en, et = f.e_b, f.e_n, f.e_t

        def cross(a, b, i, j):
            return a[i][..., 0] * b[j][..., 0] - a[j][..., 0] * b[i][..., 0]

        m_hub = [np.sum(m_n * cross(eb, en, i, j) + m_t * cross(eb, et, i, j), axis=-1)
                 for i, j in ((1, 2), (2, 0), (0, 1))]
        # in-plane rotor force (aerodynamic + inertia) and the rotor weight; only y, z matter below
        shear_n = aero_n - sc.flap_coupling * acc_f
        shear_t = aero_t - sc.blade_first_moment * om_dot
        force = [np.sum(shear_n * en[k][..., 0] + shear_t * et[k][..., 0], axis=-1) for k in range(3)]
        force[2] = force[2] - t.rotor.rotor_mass * GRAVITY
        arm = [-t.rotor.main_bearing_distance * e for e in (ct, 0.0, -st)]  # bearing -> rotor centre
        m_mb = [m_hub[0] + arm[1] * force[2] - arm[2] * force[1],
                m_hub[1] + arm[2] * force[0] - arm[0] * force[2],
                m_hub[2] + arm[0] * force[1] - arm[1] * force[0]]
        tilt = m_mb[1]
        yaw = st * m_mb[0] + ct * m_mb[2]  # about the shaft-frame z axis (sin tilt, 0, cos tilt)

        h_hub = t.rotor.hub_height
        tower_base = (
            ev.rotor_force_x * h_hub + ev.aero_tilt + sc.rna_gravity_moment
            - sc.tower_base_inertia * ev.acc_tower - h_hub * sc.flap_coupling * np.sum(nx * acc_f, axis=-1)
            + sc.rna_mass * GRAVITY * q_t
        )
        n_gear = t.drivetrain.gearbox_ratio
        out = {
            "azimuth": np.mod(x[:, L.AZIMUTH], 2 * np.pi),
            "rotor_speed": omega,
            "generator_speed": omega * n_gear,
            "pitch": x[:, L.PITCH],
            "pitch_reference": pitch_ref,
            "generator_torque": generator_torque / n_gear,
            "power_aero": ev.aero_torque * omega,
            "power_electrical": t.generator.efficiency * generator_torque * omega,
            "aero_torque": ev.aero_torque,
            "thrust": cc * np.sum(aero_n, axis=-1),
            "tower_top_displacement": q_t,
            "tower_top_velocity": x[:, L.TOWER_V],
            "tower_base_fa": tower_base,
            "shaft_tilt": tilt,
            "shaft_yaw": yaw,
            "shaft_resultant": np.hypot(tilt, yaw),
        }
        assert out.keys() == CHANNELS.keys()
        for i in range(3):
            out[f"blade_root_moop_{i + 1}"] = moop[:, i]
            out[f"blade_root_mip_{i + 1}"] = mip[:, i]
            out[f"flap_deflection_{i + 1}"] = q_f[:, i]
        return out

    def pitch_acceleration(self, x: np.ndarray, pitch_ref: np.ndarray) -> np.ndarray:
        """Pitch acceleration [rad/s^2] (n,) of the servo at states ``x`` for demand ``pitch_ref``
        (the same law as inside :meth:`derivatives`; lets a caller swap the demand cheaply)."""
        out = np.empty(x.shape[0])
        _pitch_servo_batch(np.ascontiguousarray(x), np.asarray(pitch_ref, float), self._par, out)
        return out

    def enforce_limits(self, x: np.ndarray) -> None:
        """Clip the pitch rate and angle in place after a step (hard servo limits)."""
        ps, L = self.turbine.pitch_servo, self.layout
        np.clip(x[:, L.PITCH_RATE], -ps.max_rate, ps.max_rate, out=x[:, L.PITCH_RATE])
        lo, hi = x[:, L.PITCH] < ps.min_angle, x[:, L.PITCH] > ps.max_angle
        x[:, L.PITCH] = np.clip(x[:, L.PITCH], ps.min_angle, ps.max_angle)
        x[lo & (x[:, L.PITCH_RATE] < 0), L.PITCH_RATE] = 0.0
        x[hi & (x[:, L.PITCH_RATE] > 0), L.PITCH_RATE] = 0.0
