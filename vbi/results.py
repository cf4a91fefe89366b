"""Solver histories -> one ``xarray.Dataset`` with names, units, peaks, DAF and the EN cut-off.

This is the result contract shared by ``vbi.simulate``, ``vbi-run``'s ``result.nc`` and the
studies.  Every variable carries ``units`` and ``long_name``.  Signs: vertical displacements
and accelerations positive downward, contact forces positive in compression; peaks are
magnitudes (maximum absolute value over the run).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from .solvers import Histories
from .system import System

SIGN_CONVENTION = ("vertical displacements, velocities and accelerations positive downward; "
                   "pitch positive nose-down; contact force positive in compression; "
                   "irregularity positive downward (a dip); peaks are magnitudes")


def dimensionless_groups(system: System) -> dict[str, tuple[float, str]]:
    """Thesis Table 3-1 groups, referred to the bridge's first mode (generalised mass with the
    mode scaled to a unit maximum), its circular frequency and the total bridge length."""
    br, veh = system.bridge, system.vehicle
    phi1 = br.phi[0::2, 0]
    gm = 1.0 / np.max(np.abs(phi1)) ** 2           # phi is mass-normalised
    w1 = 2 * np.pi * br.freqs[0]
    m_v = veh.total_mass
    kp, cp = veh.primary_stiffness, veh.primary_damping
    wp = np.sqrt(kp / m_v) if kp > 0 else 0.0
    return {
        "mass_ratio": (m_v / gm, "M = m_v / gm_b: vehicle to bridge (mode 1) mass ratio"),
        "stiffness_ratio": (kp / (gm * w1**2), "K = k_p / (gm_b w_b^2): primary suspension stiffness ratio"),
        "impedance_ratio": (cp / (gm * w1), "C = c_p / (gm_b w_b): primary suspension impedance ratio"),
        "frequency_ratio": (wp / w1, "Omega = w_p / w_b, w_p = sqrt(k_p / m_v)"),
        "primary_damping_ratio": (cp / (2 * m_v * wp) if wp > 0 else 0.0,
                                  "zeta_p = c_p / (2 m_v w_p): primary suspension damping ratio"),
        "wheel_mass_ratio": (float(np.sum(veh.wheel_mass)) / gm, "M_w = m_w / gm_b: wheel mass ratio"),
        "speed_parameter": (system.speed / (w1 * br.length), "S_v = v / (w_b L): speed parameter"),
        "alpha": (system.speed / (2 * br.freqs[0] * br.length), "alpha = v / (2 f1 L): speed parameter"),
    }


def _var(dims, data, units: str, long_name: str, **attrs) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name, **attrs})


def to_dataset(system: System, h: Histories, attrs: dict | None = None) -> xr.Dataset:
    """Build the result dataset of one run."""
    br, veh, geo = system.bridge, system.vehicle, system.geo
    t = system.t
    u_mid = h.q @ br.w_out
    a_mid = h.qdd @ br.w_out
    a_mid_en = h.qdd @ br.w_out_en
    loads = system.static_loads
    u_static = br.static_deflection(geo.elem, geo.N, loads)
    peak_static = float(np.max(np.abs(u_static)))
    has_body = veh.body_dof is not None
    body_u = h.u[:, veh.body_dof] if has_body else np.full(t.size, np.nan)
    body_a = h.udd[:, veh.body_dof] if has_body else np.full(t.size, np.nan)
    peak = lambda x: float(np.max(np.abs(x)))  # noqa: E731

    data = {
        "midspan_displacement": _var("time", u_mid, "m", f"bridge displacement at x = {br.x_out:g} m"),
        "midspan_acceleration": _var("time", a_mid, "m s-2",
                                     f"bridge acceleration at x = {br.x_out:g} m, unfiltered"),
        "midspan_acceleration_en": _var(
            "time", a_mid_en, "m s-2", f"bridge acceleration at x = {br.x_out:g} m, modes <= EN 1990 A2 cut-off",
            comment="projection of the acceleration field on the bridge modes with f <= max(30 Hz, 1.5 f1, f3)"),
        "static_midspan_displacement": _var("time", u_static, "m",
                                            "static displacement at the output point under the static wheel loads"),
        "body_displacement": _var("time", body_u, "m", "car-body (sprung mass) centre displacement"),
        "body_acceleration": _var("time", body_a, "m s-2", "car-body (sprung mass) centre acceleration"),
        "contact_force": _var(("time", "wheel"), h.lam, "N", "wheel-bridge contact force (compression positive)"),
        "contact_gap": _var(("time", "wheel"), h.gap, "m", "wheel displacement minus bridge displacement "
                            "minus irregularity under the wheel (0 = rigid contact held)"),
        "wheel_position": _var(("time", "wheel"), geo.x, "m", "wheel position along the bridge"),
        "irregularity": _var(("time", "wheel"), geo.r[:, :, 0], "m", "irregularity under the wheel"),
        "vehicle_displacement": _var(("time", "dof"), h.u, "m or rad", "vehicle DOF displacement (see dof_units)"),
        "vehicle_acceleration": _var(("time", "dof"), h.udd, "m s-2 or rad s-2",
                                     "vehicle DOF acceleration (see dof_units)"),
        "peak_midspan_displacement": _var((), peak(u_mid), "m", "peak bridge displacement at the output point"),
        "peak_midspan_acceleration": _var(
            (), peak(a_mid_en), "m s-2", "peak bridge acceleration at the output point (EN 1990 A2 cut-off)"),
        "peak_midspan_acceleration_unfiltered": _var((), peak(a_mid), "m s-2",
                                                     "peak bridge acceleration at the output point, unfiltered"),
        "peak_body_acceleration": _var((), peak(body_a) if has_body else np.nan, "m s-2",
                                       "peak car-body (sprung mass) acceleration"),
        "peak_static_midspan_displacement": _var((), peak_static, "m",
                                                 "peak static displacement at the output point"),
        "daf": _var((), peak(u_mid) / peak_static if peak_static > 0 else np.nan, "1",
                    "dynamic amplification factor: peak dynamic / peak static displacement at the output point"),
        "max_contact_gap": _var((), peak(h.gap) if h.gap.size else 0.0, "m", "largest |contact gap| over the run"),
        "bridge_frequency": _var("mode", br.freqs[:6], "Hz", "bridge natural frequencies (FE)"),
        "en_cutoff_frequency": _var((), br.f_cut_en, "Hz", "EN 1990 A2 cut-off max(30 Hz, 1.5 f1, f3)"),
        "speed": _var((), system.speed, "m s-1", "vehicle speed"),
    }
    for name, (val, desc) in dimensionless_groups(system).items():
        data[name] = _var((), float(val), "1", desc)
    coords = {
        "time": _var("time", t, "s", "time"),
        "wheel": _var("wheel", np.arange(veh.n_wheels), "1", "wheel (axle) index, 0 = leading"),
        "axle_offset": _var("wheel", veh.axle_offsets, "m", "distance behind the leading axle"),
        "dof": _var("dof", np.array(veh.dof_names, dtype=str), "1", "vehicle degree of freedom"),
        "dof_units": _var("dof", np.array(veh.dof_units, dtype=str), "1", "unit of each vehicle DOF"),
        "mode": _var("mode", np.arange(1, min(6, br.freqs.size) + 1), "1", "bridge mode number"),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": "vbi vehicle-bridge interaction run",
        "sign_convention": SIGN_CONVENTION,
        "vehicle": veh.name,
        "time_step": system.dt,
        "newmark_beta": system.beta,
        "newmark_gamma": system.gamma,
        "bridge_n_elements": br.beam.n_elements,
        "bridge_n_dofs": int(br.n_q),
        "bridge_reduction": "modal" if br.modal else "full",
        "bridge_rayleigh_a0": br.rayleigh[0],
        "bridge_rayleigh_a1": br.rayleigh[1],
        "time_last_axle_leaves": system.t_exit,
        **(attrs or {}),
    })
    return ds
