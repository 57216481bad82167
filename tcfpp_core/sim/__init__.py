"""The tethered-robot simulator (paper §5): robot (Eq. 5), cable (Eq. 6–7), contacts
(Eq. 8–9), pure-pursuit tracking and the §6.2 metrics.

Modules: :mod:`~tcfpp_core.sim.robot`, :mod:`~tcfpp_core.sim.cable`,
:mod:`~tcfpp_core.sim.contacts`, :mod:`~tcfpp_core.sim.simulator` (the three combined),
:mod:`~tcfpp_core.sim.pursuit`, :mod:`~tcfpp_core.sim.metrics`,
:mod:`~tcfpp_core.sim.evaluate`; parameters in :mod:`~tcfpp_core.sim.params`.
"""

from tcfpp_core.sim.params import SimParams, sim_params_from_dict

__all__ = ["SimParams", "sim_params_from_dict"]
