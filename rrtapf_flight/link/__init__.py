"""The one place that talks to Crazyflies (through cflib): links, telemetry, preflight, swarms.

Nothing above this package knows a simulated drone from a real one: a URI's scheme selects the
transport (:mod:`rrtapf_flight.link.uri`), and the simulator is reached over ``udp://``.
"""

from rrtapf_flight.link.crazyflie_link import CrazyflieLink
from rrtapf_flight.link.preflight import (
    CHECKS,
    PreflightParams,
    PreflightResult,
    require_ok,
    run_preflight,
)
from rrtapf_flight.link.samples import EstimatorReset, LinkStats, PoseSample, StatusSample
from rrtapf_flight.link.swarm import SwarmLinks
from rrtapf_flight.link.uri import SCHEMES, LinkUri, parse_uri

__all__ = [
    "CHECKS",
    "SCHEMES",
    "CrazyflieLink",
    "EstimatorReset",
    "LinkStats",
    "LinkUri",
    "PoseSample",
    "PreflightParams",
    "PreflightResult",
    "StatusSample",
    "SwarmLinks",
    "parse_uri",
    "require_ok",
    "run_preflight",
]
