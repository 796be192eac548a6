"""Numbers printed in the paper, transcribed for the tests from the paper itself, so that a test
comparing with them does not compare experiment/ or the FMUs with their own constants."""
from __future__ import annotations

import math

# Table I (hardware measurements at t = 50 s): l -> (z_track, u_total)
TABLE_I = {0.0: (0.0110, 6429.0), 0.1: (0.0116, 6444.0), 0.5: (0.0114, 6365.0),
           1.0: (0.0116, 6367.0), 1.5: (0.0121, 6328.0)}

# Section IV
C = (6.0, 6.0, 3.0, 3.0)
BETA1_0 = (0.0506, 0.0506)
BETA2_0 = (-0.0645, 0.0810)
LAMBDA = 0.999                      # for Fig. 8
PITCH_AMPLITUDE = math.radians(40.0)
PITCH_FREQUENCY = 0.05              # Hz; the yaw reference is 0


def mu(level: float) -> float:
    """Eq. (45) as Fig. 8 evaluates it: beta_i = beta_hat_i(0), delta = l/2 (eq. 40 with
    u_k0 = 0, equal intervals), c0 = min(c); |beta_i| is the Euclidean norm of row i."""
    delta = level / 2
    return (math.hypot(math.hypot(*BETA1_0) * delta, math.hypot(*BETA2_0) * delta)
            / (LAMBDA * min(C)))
