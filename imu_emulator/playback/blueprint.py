"""The default blueprint: the first screen of a replay tells the story of the coast.

Left: the map (truth, nav, GPS fixes, racetrack) over the 3D view at the fix. Right, top to
bottom: the horizontal error against the HAL; north, east and down error inside their 3-sigma
bounds; GPS availability, bank and heading; the filter's bias estimates beside the event log.
Every plot spans the whole flight; the side panels start collapsed.
"""

import rerun.blueprint as rrb

from .recording import FLIGHT_TIME, HAL_NPA_M


def default_blueprint(*, hal_m: float = HAL_NPA_M) -> rrb.Blueprint:
    """The replay layout (module docstring); ``hal_m`` names the HAL in the error plot's title."""
    whole_flight = rrb.TimeAxis(view_range=rrb.TimeRange(  # every plot shows the whole flight
        start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()))

    def plot(name: str, *contents: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/", contents=list(contents),
                                  plot_legend=rrb.Corner2D.LeftTop, axis_x=whole_flight)

    left = rrb.Vertical(
        rrb.MapView(origin="/map", name="Track: truth, nav, GPS fixes, racetrack"),
        rrb.Spatial3DView(origin="/world", name="Local ENU at the fix"),
        row_shares=[3, 2])
    right = rrb.Vertical(
        plot(f"Horizontal error vs HAL {hal_m:.0f} m", "/nav/error/horizontal", "/nav/error/hal",
             "/nav/error/containment"),
        rrb.Horizontal(*(plot(f"{a.capitalize()} error, +-3 sigma", f"/nav/error/{a}")
                         for a in ("north", "east", "down"))),
        rrb.Horizontal(plot("GPS to the filter", "/gps/available"),
                       plot("Bank (deg)", "/flight/bank/**"),
                       plot("Heading (deg)", "/flight/heading/**")),
        rrb.Horizontal(plot("Gyro bias estimate (deg/h)", "/nav/filter/gyro_bias"),
                       plot("Accel bias estimate (ug)", "/nav/filter/accel_bias"),
                       rrb.TextLogView(origin="/events", name="Events")),
        row_shares=[3, 2, 2, 2])
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[2, 3]),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed", timeline=FLIGHT_TIME))
