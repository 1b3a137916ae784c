"""The flight stage: JSBSim flies the scenario's racetrack hold under the project's autopilot.

``fly(scenario) -> Flight`` (truth at the JSBSim rate, the event timeline, the hold geometry,
and an error reason if the flight ended early); ``flight_summary(flight)`` is the ``flight``
block of summary.json.

Modules: ``fdm`` (the JSBSim session and truth recorder), ``hold`` (racetrack geometry),
``path`` (lines, arcs, Dubins joins), ``plan`` (entries and the whole timeline as a ground
path), ``guidance`` (LNAV), ``approach`` (the RNAV approach after the hold and its vertical
path), ``session`` (``fly``: the loop), ``summary`` and ``approach_summary``, ``truth`` (the
shared contract).
"""

from imu_emulator.flight.hold import HoldGeometry, entry_kind
from imu_emulator.flight.session import Flight, fly
from imu_emulator.flight.summary import SUMMARY_KEYS, flight_summary, hold_segments
from imu_emulator.flight.truth import FlightEvent, Truth, event_time

__all__ = ["fly", "Flight", "HoldGeometry", "entry_kind", "flight_summary", "hold_segments",
           "SUMMARY_KEYS", "FlightEvent", "Truth", "event_time"]
