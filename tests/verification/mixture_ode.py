"""ODE oracle for spatially uniform two-phase layers: graflow's own closures
(graflow.physics.mixture, graflow.physics.dilatancy, graflow.physics.friction) assembled into du/dt without any
splitting, integrated by scipy's solve_ivp (LSODA, rtol 1e-10).

State y = (h^g, h^g ū^g, h^pf, h^pf ū^pf, h^m φ^s, h^m φ^s ū^s, h^m φ^f, h^m φ^f ū^f), the
rows of graflow.numerics.multilayer. Uniform layers have no flux differences and no
non-conservative products, and ∂x(h^m φ^f (ū^s − ū^f)) = 0, so S = h^m γ̇ tanψ. The pure
grain layer rides locked on the mixture grains (valid while the interface friction it needs,
g sinζ − a_s per unit mass, stays below μ(0) g cosζ; the caller's slope ensures it).
Manning friction is off (n = 0) in these tests.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

from graflow.physics.dilatancy import contact_pressure, dilatancy_weight, shear_thickness
from graflow.physics.mixture import drag_coefficient, mu_of_viscous_number


class UniformMixture:
    def __init__(self, slope_deg, rho_s, rho_f, eta, d, phi_g, phi_c, k2, k3, k4, mu1, mu2, i0,
                 phi_max=0.675, dilatancy=True, g=9.81, phi_lo=0.4):
        z = math.radians(slope_deg)
        self.gs, self.gc = g * math.sin(z), g * math.cos(z)
        self.__dict__.update(rho_s=rho_s, rho_f=rho_f, eta=eta, d=d, phi_g=phi_g, phi_c=phi_c,
                             k2=k2, k3=k3, k4=k4, mu1=mu1, mu2=mu2, i0=i0, phi_max=phi_max,
                             dilatancy=dilatancy, phi_lo=phi_lo)

    def shear_thickness(self, y):
        return shear_thickness(y[4] + y[6], y[0], self.d)

    def pressure(self, y):
        """(p_c, tanψ, p_e): the contact pressure under the mixture and the grain layer it
        carries (graflow.physics.dilatancy, flat bed: no curvature load)."""
        hs, hw = y[4], y[6]
        hm = hs + hw
        us = y[5] / hs
        p_extra = self.rho_s * self.phi_g * y[0] * self.gc
        return contact_pressure(hm, self.shear_thickness(y), hs / hm, us, p_extra, self.rho_s,
                                self.rho_f, self.gc, self.eta, self.d, self.phi_c, self.phi_lo,
                                self.k2, self.k3, self.k4 * self.weight(y), self.dilatancy)

    def weight(self, y):
        """The dilatancy weight of graflow.physics.dilatancy (h_on = d: these layers are
        thicker than h_min)."""
        return dilatancy_weight(y[4] + y[6], self.d)

    def rhs(self, _t, y):
        hg, hf, hs, hw = y[0], y[2], y[4], y[6]
        hm = hs + hw
        phi = hs / hm
        ug = y[1] / hg if hg > 0 else 0.0
        uf = y[3] / hf if hf > 0 else 0.0
        us, uw = y[5] / hs, y[7] / hw
        p_c, tan_psi, _ = self.pressure(y)
        h_shear = self.shear_thickness(y)
        dy = np.zeros(8)
        # gravity on every layer and phase
        dy[1], dy[3], dy[5], dy[7] = self.gs * hg, self.gs * hf, self.gs * hs, self.gs * hw
        # mass transfer (Eqs. 75, 78 with ∂x(...) = 0), momentum from the layer it leaves
        # h^m γ̇ tanψ, γ̇ = 3|ū^s|/h_γ, with the dilatancy weight
        s_rate = 3.0 * abs(us) * hm / h_shear * tan_psi * self.weight(y)
        if s_rate > 0 and hf > 0:
            dy[2] -= s_rate; dy[3] -= s_rate * uf; dy[6] += s_rate; dy[7] += s_rate * uf
        elif s_rate > 0:
            r = s_rate * phi / (1 - phi)
            dy[4] -= r; dy[5] -= r * us; dy[0] += r / self.phi_g; dy[1] += r / self.phi_g * us
        elif s_rate < 0 and hg > 0 and phi < self.phi_max:
            r = -s_rate * phi / (1 - phi)
            dy[4] += r; dy[5] += r * ug; dy[0] -= r / self.phi_g; dy[1] -= r / self.phi_g * ug
        elif s_rate < 0:
            dy[6] += s_rate; dy[7] += s_rate * uw; dy[2] -= s_rate; dy[3] -= s_rate * uw
        # Darcy drag (Eq. 7), per unit intrinsic density of each phase
        drag = drag_coefficient(phi, self.eta, self.d) * hm * (uw - us)
        dy[5] += drag / self.rho_s
        dy[7] -= drag / self.rho_f
        # basal friction of the mixture grains with the locked grain layer (Eq. 49, μ(Iv))
        load = p_c / self.rho_s  # the contact pressure includes the grain layer's weight
        if load > 0 and us >= 0:
            iv = 3.0 * self.eta * us / (h_shear * self.rho_s * load)
            force = mu_of_viscous_number(iv, self.mu1, self.mu2, self.i0, self.phi_c) * load
            mass = hs + self.phi_g * hg
            # the locked pair (mixture grains + grain layer) shares gravity and friction
            acc = (self.gs * mass + drag / self.rho_s - force) / mass
            dy[5] = acc * hs + dy[4] * us  # d(hs us) = hs a + us dhs
            dy[1] = acc * hg + dy[0] * us if hg > 0 else dy[1]
        return dy

    def solve(self, y0, times):
        sol = solve_ivp(self.rhs, (times[0], times[-1]), y0, t_eval=times, method="LSODA",
                        rtol=1e-10, atol=1e-13)
        assert sol.success, sol.message
        return sol.y
