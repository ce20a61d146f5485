r"""The analytic curves of De Groote et al. (2016), as OpenSim's ``DeGrooteFregly2016Muscle``.

De Groote F, Kinney AL, Rao AV, Fregly BJ (2016) Evaluation of direct collocation optimal
control problem formulations for solving the muscle redundancy problem. Ann Biomed Eng
44:2922-2936, supplementary material. With :math:`\tilde l` the normalised fibre length and
:math:`\tilde v` the fibre velocity in maximum contraction velocities (shortening negative):

* active force-length, a sum of three Gaussian-like terms
  :math:`\sum_i b_{1i} \exp\!\big(-\tfrac12 (x - b_{2i})^2 / (b_{3i} + b_{4i} x)^2\big)` at
  :math:`x = (\tilde l - 1)/s + 1` (``active_force_width_scale`` :math:`s`);
* passive force-length
  :math:`(e^{k_{PE} (\tilde l - 1)/\varepsilon_0} - e^{k_{PE} (0.2 - 1)/\varepsilon_0}) /
  (e^{k_{PE}} - e^{k_{PE} (0.2 - 1)/\varepsilon_0})`, :math:`k_{PE} = 4`, zero at the
  shortest fibre length 0.2 (OpenSim's form of the paper's curve, which is the Thelen curve);
* force-velocity :math:`d_1 \ln\!\big(d_2 \tilde v + d_3 + \sqrt{(d_2 \tilde v + d_3)^2 + 1}\big)
  + d_4`, with the paper's :math:`d_2 = -8.149`, :math:`d_3 = -0.374` and :math:`d_1, d_4`
  solved here so that the curve passes exactly through :math:`(-1, 0)` and :math:`(0, 1)` (the
  paper's rounded :math:`d_1, d_4` miss them slightly, as OpenSim notes too);
* tendon :math:`c_1 e^{k_T (\tilde l_T - c_2)} - c_3` with :math:`c_1 = 0.2` and, as in
  OpenSim, :math:`c_2 = 1`, :math:`c_3 = 0.2` (zero force at the slack length), :math:`k_T`
  from the tendon strain at one normalised force.

The :math:`b` constants are those of the authors' released code (simtk.org project
``optcntrlmuscle``, more digits than the supplement), with :math:`b_{11}` set so that the
active curve is exactly 1 at the optimal length.
"""

from __future__ import annotations

import numpy as np

_B = np.array(
    [  # b1, b2, b3, b4 of the three Gaussian-like terms
        [np.nan, 1.055033428970575, 0.162384573599574, 0.063303448465465],
        [0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188],
        [0.1, 1.0, 0.5 * np.sqrt(0.5), 0.0],
    ]
)


def _gaussian_like(x, b1, b2, b3, b4):
    return b1 * np.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2)


_B[0, 0] = (1.0 - _gaussian_like(1.0, *_B[1]) - _gaussian_like(1.0, *_B[2])) / _gaussian_like(
    1.0, 1.0, *_B[0, 1:]
)
_D2, _D3 = -8.149, -0.374
_D1 = 1.0 / (np.arcsinh(_D3) - np.arcsinh(_D3 - _D2))  # through (0, 1) and (-1, 0)
_D4 = 1.0 - _D1 * np.arcsinh(_D3)
K_PASSIVE = 4.0
MIN_NORM_FIBER_LENGTH = 0.2
_C1, _C2, _C3 = 0.2, 1.0, 0.2


def active_force_length(l_norm, *, width_scale: float = 1.0):
    """Active force-length multiplier (1 at the optimal length)."""
    x = (np.asarray(l_norm, dtype=float) - 1.0) / width_scale + 1.0
    return sum(_gaussian_like(x, *b) for b in _B)


def passive_force_length(l_norm, *, strain_at_one_norm_force: float = 0.6):
    """Passive force-length multiplier (0 at 0.2 optimal lengths, 1 at
    :math:`1 + \\varepsilon_0`)."""
    e0 = strain_at_one_norm_force
    offset = np.exp(K_PASSIVE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0)
    x = np.asarray(l_norm, dtype=float)
    return (np.exp(K_PASSIVE * (x - 1.0) / e0) - offset) / (np.exp(K_PASSIVE) - offset)


def force_velocity(v_norm):
    """Force-velocity multiplier (0 at -1, 1 at 0; about 1.79 at 1)."""
    return _D1 * np.arcsinh(_D2 * np.asarray(v_norm, dtype=float) + _D3) + _D4


def tendon_force_length(lt_norm, *, strain_at_one_norm_force: float = 0.049):
    """Tendon force multiplier against normalised tendon length (0 at 1, 1 at
    :math:`1 + \\varepsilon_0`)."""
    k_t = np.log((1.0 + _C3) / _C1) / (1.0 + strain_at_one_norm_force - _C2)
    return _C1 * np.exp(k_t * (np.asarray(lt_norm, dtype=float) - _C2)) - _C3
