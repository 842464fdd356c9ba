"""Plain NumPy/SciPy twin of the compiled time loop, for tests only.

It integrates the same equations as :func:`pantocat.dynamics._kernels.run_steps` in the most
direct way: the HHT/Newmark right-hand side is built from M, C and K products (no S = pM + qK
shortcut), every influence column is a full banded solve (no truncation), and the active set of
contact and slack droppers is found by the same fixed-point rule on a dense small system. Slow
(a Python loop with SciPy calls per step); use it on short runs of small models.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pantocat.dynamics.simulate import PreparedRun
from pantocat.fem.banded import band_matvec, cho_solve, cholesky
from pantocat.statics.equilibrium import contact_load_vector, static_contact_wire_height, take


def reference_run(prepared: PreparedRun, n_steps: int) -> dict[str, NDArray[np.float64]]:
    """Integrate ``n_steps`` steps; return the contact force, head displacement and u per step."""
    system = prepared.system
    co = prepared.coefficients
    a0, a1, a2, a3, a4, a5 = co.a0, co.a1, co.a2, co.a3, co.a4, co.a5
    alpha, gamma, dt = co.alpha, co.gamma, co.dt
    cm, ck = system.damping_alpha, system.damping_beta
    m_band, k_band = system.mass, system.stiffness
    c_band = cm * m_band + ck * k_band
    factor = cholesky(a0 * m_band + (1 + alpha) * (a1 * c_band + k_band))
    drop = system.droppers
    n_d = drop.node.size
    g = np.zeros((system.n_dofs, n_d))
    for d in range(n_d):
        if drop.messenger_dof[d] >= 0:
            g[drop.messenger_dof[d], d] += 1.0
        if drop.contact_dof[d] >= 0:
            g[drop.contact_dof[d], d] -= 1.0
    w_drop = cho_solve(factor, g)
    ratio = drop.compression_ratio
    panto = prepared.pantograph
    mp, cp, kp, fp = panto.mass, panto.damping, panto.stiffness, panto.force
    sp_inv = np.linalg.inv(a0 * mp + (1 + alpha) * (a1 * cp + kp))
    run = prepared.case.run
    kc, ref = run.contact_stiffness, system.reference_height
    moving = prepared.moving_force

    u = prepared.initial.displacement.copy()
    v = np.zeros_like(u)
    acc = np.zeros_like(u)
    up = prepared.initial.pantograph_displacement.astype(float).copy()
    vp, ap = np.zeros_like(up), np.zeros_like(up)
    fc = prepared.initial.contact_force
    slack = prepared.initial.slack.copy()
    c_slack = prepared.initial.slack_force.copy()
    n_prev = contact_load_vector(system, run.start_position)
    contact = fc > 0
    out_fc, out_head, out_u = [], [], []
    for k in range(1, n_steps + 1):
        x = run.start_position + run.speed * k * dt
        f_prev = fc * n_prev + g @ c_slack
        rhs = (band_matvec(m_band, a0 * u + a2 * v + a3 * acc)
               + (1 + alpha) * band_matvec(c_band, a1 * u + a4 * v + a5 * acc)
               + alpha * (band_matvec(c_band, v) + band_matvec(k_band, u)) - alpha * f_prev)
        u_free = cho_solve(factor, rhs)
        rhs_p = (mp @ (a0 * up + a2 * vp + a3 * ap) + (1 + alpha) * cp @ (a1 * up + a4 * vp + a5 * ap)
                 + alpha * (cp @ vp + kp @ up) + fp)
        rhs_p[0] += alpha * fc
        up_free = sp_inv @ rhs_p
        load = contact_load_vector(system, x)
        w_c = cho_solve(factor, load)
        gap_free = ref + up_free[0] - static_contact_wire_height(system, x) - load @ u_free
        # a slack dropper also loses its stiffness-proportional damping ck k_d (g · v[n+1])
        viscous = 1 + ck * a1
        t_corr = (drop.preload + drop.stiffness * viscous * (g.T @ u_free)
                  - ck * drop.stiffness * (g.T @ (a1 * u + a4 * v + a5 * acc)))
        b1 = 1 + alpha
        for _ in range(100):
            act = np.flatnonzero(slack)
            m = act.size + 1
            a = np.eye(m)
            b = np.zeros(m)
            if moving is not None:
                b[0] = moving
            elif contact:
                a[0, 0] = 1 + kc * b1 * (sp_inv[0, 0] + load @ w_c)
                a[0, 1:] = kc * b1 * (load @ w_drop[:, act])
                b[0] = kc * gap_free
            scale = (1 - ratio) * drop.stiffness[act] * viscous * b1
            a[1:, 0] = -scale * (g[:, act].T @ w_c)
            a[1:, 1:] -= scale[:, None] * (g[:, act].T @ w_drop[:, act])
            b[1:] = (1 - ratio) * t_corr[act]
            sol = np.linalg.solve(a, b)
            f, c = sol[0], sol[1:]
            changed = False
            if moving is None:
                if contact and f <= 0:
                    contact, changed = False, True
                elif not contact and gap_free - b1 * (load @ w_drop[:, act]) @ c > 0:
                    contact, changed = True, True
            # slack when the total (elastic + viscous) force would push
            tension = t_corr + drop.stiffness * viscous * b1 * (g.T @ (f * w_c + w_drop[:, act] @ c))
            new_slack = (tension < 0) & (ratio < 1)
            if not np.array_equal(new_slack, slack):
                slack, changed = new_slack, True
            if not changed:
                break
        fc = f if (contact or moving is not None) else 0.0
        u_new = u_free + b1 * (fc * w_c + w_drop[:, act] @ c)
        a_new = a0 * (u_new - u) - a2 * v - a3 * acc
        v = v + dt * ((1 - gamma) * acc + gamma * a_new)
        acc, u = a_new, u_new
        up_new = up_free - b1 * fc * sp_inv[:, 0]
        ap_new = a0 * (up_new - up) - a2 * vp - a3 * ap
        vp = vp + dt * ((1 - gamma) * ap + gamma * ap_new)
        ap, up = ap_new, up_new
        c_slack = np.zeros(n_d)
        c_slack[act] = c
        n_prev = load
        out_fc.append(fc)
        out_head.append(up[0])
        out_u.append(take(u, drop.contact_dof).copy())
    return {"contact_force": np.array(out_fc), "head": np.array(out_head),
            "contact_wire_at_droppers": np.array(out_u)}
