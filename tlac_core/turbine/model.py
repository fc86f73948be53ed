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
from tlac_core.turbine.sensors import BLADE_CHANNELS, CHANNELS
from tlac_core.turbine.structure import GRAVITY, structure_constants

__all__ = ["StateLayout", "TurbineModel", "Evaluation"]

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
    rotor_force_z: np.ndarray  #: aerodynamic rotor force along ground z (n,) [N]
    azimuth: np.ndarray  #: rotor azimuth of the evaluated states (n,) [rad]


#: Columns of ``Evaluation.blade_sums``: sums over a blade's elements of p_n dr, p_t dr,
#: p_n (r - r_hub) dr, p_t (r - r_hub) dr, p_n r dr, p_t r dr.
BLADE_SUMS = ("pn", "pt", "pn_root", "pt_root", "pn_r", "pt_r")

# indices into the packed constant vector of the kernel
(_CC, _SC, _CT, _ST, _RHO, _TIP, _HUB, _NB, _STEP, _PW, _PZ, _PMAXACC, _PMAXRATE, _PMIN, _PMAX,
 _MF, _SF, _KF, _CF, _KCF, _MT, _KT, _CT_D, _PHIT, _HR, _GRAV_M, _J, _MODE_R, _GRAV, _STEADY, _XROT,
 _NPAR) = range(32)
_GEO_R, _GEO_DR, _GEO_CHORD, _GEO_TWIST, _GEO_MODE = range(5)


@aero.jit
def _positions_kernel(x, geo, par, out):
    """Element positions of :meth:`TurbineModel.element_positions` (same frames as the kernel)."""
    cc, sc_, ct, st = par[_CC], par[_SC], par[_CT], par[_ST]
    for c in range(x.shape[0]):
        for b in range(3):
            psi = x[c, 0] + 2.0 * math.pi * b / 3.0
            cp, sp = math.cos(psi), math.sin(psi)
            bx, by, bz = cc * cp * st - sc_ * ct, -cc * sp, cc * cp * ct + sc_ * st
            nx = cc * ct + sc_ * cp * st
            for e in range(geo.shape[1]):
                r = geo[_GEO_R, e]
                out[0, c, b, e] = bx * r + x[c, 2] + geo[_GEO_MODE, e] * x[c, 4 + b] * nx
                out[1, c, b, e] = by * r
                out[2, c, b, e] = bz * r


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
    loads = np.empty((aero.N_LOAD_ROWS, n_el))
    tau_ratio = np.empty(n_el)  # Øye's second time constant over the first, per element
    for e in range(n_el):
        tau_ratio[e] = 0.39 - 0.26 * (geo[_GEO_R, e] / tip) ** 2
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
            for e in range(n_el):  # the sums apart: the loop above vectorises
                sum_vn += vn_b[b, e]
                sum_wn += x[c, i0 + (1 * 3 + b) * n_el + e]
        u0 = sum_vn / (3 * n_el)
        tau1 = aero.oye_time_constant(sum_wn / (3 * n_el) / max(u0, 1.0), u0, tip)
        steady = par[_STEADY] > 0.0  # pseudo-time constants of 1 s: one unit step relaxes fully
        torque = 0.0
        fx = 0.0
        fz = 0.0
        tilt = 0.0
        for b in range(3):
            j0 = i0 + b * n_el
            w_n = x[c, j0 + 3 * n_el:j0 + 4 * n_el]
            w_t = x[c, j0 + 9 * n_el:j0 + 10 * n_el]
            aero.blade_loads(vn_b[b], vt_b[b], vip_b[b], w_n, w_t, pitch, geo[_GEO_TWIST], geo[_GEO_CHORD],
                             geo[_GEO_R], cl, cd, step, nb, tip, hub, rho, loads)
            t1 = 1.0 if steady else tau1
            for e in range(n_el):  # Øye's filter (vectorises), then the sums
                j = j0 + e
                y_n, y_t = x[c, j], x[c, j + 6 * n_el]
                wqs_n, wqs_t = loads[2, e], loads[3, e]
                t2 = 1.0 if steady else tau_ratio[e] * tau1
                dx[c, j] = ((1.0 - aero.OYE_K) * wqs_n - y_n) / t1
                dx[c, j + 3 * n_el] = (y_n + aero.OYE_K * wqs_n - w_n[e]) / t2
                dx[c, j + 6 * n_el] = ((1.0 - aero.OYE_K) * wqs_t - y_t) / t1
                dx[c, j + 9 * n_el] = (y_t + aero.OYE_K * wqs_t - w_t[e]) / t2
            s[:] = 0.0
            s_mode = 0.0
            for e in range(n_el):
                p_n, p_t = loads[0, e], loads[1, e]
                r, dr = geo[_GEO_R, e], geo[_GEO_DR, e]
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
                    elem_out[c, b, e, 2] = loads[4, e]
                    elem_out[c, b, e, 3] = loads[5, e]
            for k in range(6):
                sums[c, b, k] = s[k]
            torque += cc * s[5]
            fx += s[0] * nx[b] + s[1] * tx[b]
            fz += s[0] * ez[b] + s[1] * tz[b]
            tilt += s[4] * (bz[b] * nx[b] - bx[b] * ez[b]) + s[5] * (bz[b] * tx[b] - bx[b] * tz[b])
            # generalised flap force: aero + gravity + cone centrifugal - damping - stiffness
            cos_psi = math.cos(x[c, 0] + 2.0 * math.pi * b / 3.0)
            g_n = par[_GRAV] * (cc * st - sc_ * cos_psi * ct)
            k_flap = par[_KF] + par[_KCF] * omega * omega
            r_f[b] = (s_mode + par[_SF] * g_n + omega * omega * cc * sc_ * par[_MODE_R]
                      - par[_CF] * x[c, 7 + b] - k_flap * x[c, 4 + b])
        phi_t = par[_PHIT]
        # generalised force: the rotor force at the top, and the top moment of the rotor force
        # (acting at the rotor centre, h_r above and x_rot downwind of the top) and the weights
        r_t = (fx * (1.0 + par[_HR] * phi_t) + (tilt - par[_XROT] * fz + par[_GRAV_M]) * phi_t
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
        case_out[c, 5] = fz


@aero.jit
def _channels_kernel(x, sums, acc_f, cases, lp, out):
    """Load channels of :meth:`TurbineModel.channels`, rows in ``channel_names`` order.

    ``cases`` columns: tower-top acceleration, rotor acceleration, aerodynamic torque, rotor
    force along x, aerodynamic tilt moment, generator torque (low-speed shaft), pitch demand,
    rotor force along z.
    """
    cc, sn, ct, st, g, rh = lp[0], lp[1], lp[2], lp[3], lp[4], lp[5]
    s_static, i_root, s_mode, s_mode_r = lp[6], lp[7], lp[8], lp[9]
    m_blade, s_flap, s_first, m_rotor, d_bearing = lp[10], lp[11], lp[12], lp[13], lp[14]
    h_hub, m_grav, i_base, m_rna, gear, eta = lp[15], lp[16], lp[17], lp[18], lp[19], lp[20]
    x_rot = lp[21]
    for c in range(x.shape[0]):
        omega, q_t = x[c, 1], x[c, 2]
        acc_t, om_dot = cases[c, 0], cases[c, 1]
        om2 = omega * omega
        m_hub = np.zeros(3)
        force = np.zeros(3)
        flap_x = 0.0
        thrust = 0.0
        for b in range(3):
            psi = x[c, 0] + 2.0 * math.pi * b / 3.0
            cp, sp = math.cos(psi), math.sin(psi)
            er = (cp * st, -sp, cp * ct)
            eb = (cc * er[0] - sn * ct, cc * er[1], cc * er[2] + sn * st)
            en = (cc * ct + sn * er[0], sn * er[1], -cc * st + sn * er[2])
            et = (-sp * st, -cp, -sp * ct)
            g_n = g * (cc * st - sn * cp * ct)  # gravity per unit mass along the flap direction
            g_t = g * sp * ct  # ... along the direction of motion
            a_f = acc_f[c, b]
            # blade root: aero + gravity + cone centrifugal - flap/tower inertia - centrifugal relief
            moop = (sums[c, b, 2] + s_static * g_n + om2 * cc * sn * i_root - s_mode * a_f
                    - s_static * en[0] * acc_t - om2 * s_mode_r * x[c, 4 + b])
            mip = sums[c, b, 3] + s_static * g_t - i_root * om_dot
            out[16 + b, c] = moop
            out[19 + b, c] = mip
            out[22 + b, c] = x[c, 4 + b]
            # about the rotor centre (root moment + hub radius x shear), ground axes
            m_n = moop + rh * (sums[c, b, 0] + m_blade * g_n - s_flap * a_f)
            m_t = mip + rh * (sums[c, b, 1] + m_blade * g_t - s_first * om_dot)
            for k in range(3):
                i, j = (k + 1) % 3, (k + 2) % 3
                m_hub[k] += m_n * (eb[i] * en[j] - eb[j] * en[i]) + m_t * (eb[i] * et[j] - eb[j] * et[i])
            shear_n = sums[c, b, 0] - s_flap * a_f
            shear_t = sums[c, b, 1] - s_first * om_dot
            for k in range(3):
                force[k] += shear_n * en[k] + shear_t * et[k]
            flap_x += en[0] * a_f
            thrust += sums[c, b, 0]
        force[2] -= m_rotor * g
        arm = (-d_bearing * ct, 0.0, d_bearing * st)  # main bearing -> rotor centre
        m_mb0 = m_hub[0] + arm[1] * force[2] - arm[2] * force[1]
        tilt = m_hub[1] + arm[2] * force[0] - arm[0] * force[2]
        m_mb2 = m_hub[2] + arm[0] * force[1] - arm[1] * force[0]
        yaw = st * m_mb0 + ct * m_mb2  # about the shaft-frame z axis (sin tilt, 0, cos tilt)
        q_gen = cases[c, 5]
        out[0, c] = x[c, 0]  # unwrapped: the recorder averages samples (see sensors.CHANNELS)
        out[1, c] = omega
        out[2, c] = omega * gear
        out[3, c] = x[c, 10]
        out[4, c] = cases[c, 6]
        out[5, c] = q_gen / gear
        out[6, c] = cases[c, 2] * omega
        out[7, c] = eta * q_gen * omega
        out[8, c] = cases[c, 2]
        out[9, c] = cc * thrust
        out[10, c] = q_t
        out[11, c] = x[c, 3]
        # moment about the tower base of the rotor force (at the rotor centre, h_hub up and x_rot
        # downwind), the rotor's aerodynamic tilt moment, the rotor and nacelle weights, the inertia,
        # and the P-delta moment of the displaced tower-top mass
        out[12, c] = (cases[c, 3] * h_hub - cases[c, 7] * x_rot + cases[c, 4] + m_grav - i_base * acc_t
                      - h_hub * s_flap * flap_x + m_rna * g * q_t)
        out[13, c] = tilt
        out[14, c] = yaw
        out[15, c] = math.hypot(tilt, yaw)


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
        par[_XROT] = sc.rotor_downwind_of_tower
        self._par = par
        self._steady_par = par.copy()
        self._steady_par[_STEADY] = 1.0
        rot, t = turbine.rotor, turbine
        self._load_par = np.array([
            self.cos_cone, self.sin_cone, self.cos_tilt, self.sin_tilt, GRAVITY, el.hub_radius,
            sc.blade_static_moment, sc.blade_root_inertia, sc.blade_mode_moment, sc.blade_mode_radius_moment,
            sc.blade_mass, sc.flap_coupling, sc.blade_first_moment, rot.rotor_mass, rot.main_bearing_distance,
            rot.hub_height, sc.rna_gravity_moment, sc.tower_base_inertia, sc.rna_mass,
            t.drivetrain.gearbox_ratio, t.generator.efficiency, sc.rotor_downwind_of_tower])
        self.channel_names = list(CHANNELS) + [f"{b}_{i + 1}" for b in BLADE_CHANNELS for i in range(3)]
        self._no_elem = np.empty((0, 0, 0, 0))

    @property
    def n_elements(self) -> int:
        return self.el.n

    # -- kinematics -------------------------------------------------------------------------
    def flap_downwind(self, azimuth: np.ndarray) -> np.ndarray:
        """Downwind (ground x) component of each blade's flap direction e_n, (n, 3), for rotor
        azimuth (n,) [rad]: how much of a flap motion moves the tower top."""
        psi = np.asarray(azimuth)[:, None] + _BLADE_OFFSETS
        return self.cos_cone * self.cos_tilt + self.sin_cone * np.cos(psi) * self.sin_tilt


    def element_positions(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """Element positions (x, y, z), each (n, 3, n_el), relative to the rotor centre [m]: r e_b,
        moved downwind by the tower-top and flap displacements (the wind samples there)."""
        out = np.empty((3, x.shape[0], 3, self.n_elements))
        _positions_kernel(np.ascontiguousarray(x), self._geo, self._par, out)
        return out[0], out[1], out[2]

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
        case = np.empty((n, 6))
        u, v, w = (np.ascontiguousarray(a, dtype=np.float64) for a in inflow)
        _derivative_kernel(
            np.ascontiguousarray(x), np.asarray(pitch_ref, float), np.asarray(generator_torque, float),
            u, v, w, self._geo, self.el.cl_table, self.el.cd_table, self._steady_par if steady else self._par,
            dx, sums, acc_f, case,
            self._no_elem if element_out is None else element_out,
        )
        return Evaluation(dx, sums, acc_f, case[:, 0], case[:, 1], case[:, 2], case[:, 3], case[:, 4], case[:, 5],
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
        in-plane force and weight to the main bearing. Tower-bottom moment: the rotor force at the
        rotor centre (hub height, overhang upwind), the rotor's aerodynamic tilt moment, the weights
        of the nacelle, the hub and the coned blades, the modal inertia of tower and blades, and the
        P-delta moment of the tower-top mass. Loads act on the undeformed geometry (the tower-top
        displacement enters only through the P-delta term).
        """
        out = np.empty((len(self.channel_names), x.shape[0]))
        cases = np.stack([ev.acc_tower, ev.omega_dot, ev.aero_torque, ev.rotor_force_x, ev.aero_tilt,
                          np.asarray(generator_torque, float), np.asarray(pitch_ref, float), ev.rotor_force_z],
                         axis=1)
        _channels_kernel(np.ascontiguousarray(x), ev.blade_sums, ev.acc_flap, cases, self._load_par, out)
        return dict(zip(self.channel_names, out, strict=True))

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
