"""Where the open-loop model is known to be wrong about a gait (docs/physics.md, measured on
the twin): the warnings ``optimize`` prints beside its answer."""
from __future__ import annotations

from typing import List

from ..model.description.params import Gait

BETA_TOLERANCE = 0.02        # |beta - 0.5| within this is the two-feet trot the model describes
SWING_OVER_STANCE = 2.0      # a swing this many times longer than the stance


def model_warnings(gait: Gait) -> List[str]:
    """Why the model's energy cost for ``gait`` should not be trusted (empty: no known reason)."""
    beta = float(gait.duty_cycle)
    out = []
    if beta < 0.5 - BETA_TOLERANCE:
        out.append(f"beta {beta:.2f} < 0.5: the trot has flight phases, which the model does not "
                   "have (on the twin it costs 1.4-1.9x the prediction at beta 0.3-0.4)")
    if beta > 0.5 + BETA_TOLERANCE:
        out.append(f"beta {beta:.2f} > 0.5: four feet are down at once, where the model's "
                   "two-leg forces are wrong (on the twin 1.3x the prediction at beta 0.6)")
    if (1.0 - beta) > SWING_OVER_STANCE * beta:
        out.append(f"the swing ({(1 - beta) * float(gait.gait_cycle):.3f} s) is more than "
                   f"{SWING_OVER_STANCE:g}x the stance ({beta * float(gait.gait_cycle):.3f} s)")
    return out
