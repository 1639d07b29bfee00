"""Every tunable of the method and the runner, as frozen dataclasses in SI units.

They sit below every other layer (a mission file fills them; the planner, the APF, the
controller and the runner read them), so no lower layer imports a higher one for its types:

- :mod:`rrtapf_flight.params.planning`: :class:`RrtParams` (eqs. 1-2), :class:`SmoothingParams`
  (eq. 3);
- :mod:`rrtapf_flight.params.apf`: :class:`ApfParams` (eqs. 4-11 and the paper's open points);
- :mod:`rrtapf_flight.params.control`: :class:`ControlParams` (navigator, references, onboard
  controller), :class:`SafetyParams` (monitors and their reactions).

In a mission file each field is written without its unit suffix, in the file's units.
"""

from rrtapf_flight.params.apf import ApfParams
from rrtapf_flight.params.control import ControlParams, SafetyParams
from rrtapf_flight.params.planning import RrtParams, SmoothingParams

__all__ = ["ApfParams", "ControlParams", "RrtParams", "SafetyParams", "SmoothingParams"]
