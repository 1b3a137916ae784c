"""Short scenarios the tests share: one racetrack cycle after half a minute to the fix."""

# one cycle of the c172p's hold, a perfect IMU at 5 Hz, the nav output at 1 Hz: a Monte Carlo
# study that runs in seconds
MONTECARLO_SHORT = """\
name = "short"
seed = 2
[hold]
cycles = 1
[approach]
minutes_to_fix = 0.5
[imu]
preset = "perfect"
rate_hz = 5.0
[nav]
output_hz = 1.0
filter.covariance_rate_hz = 5.0
[record]
imu_ros_hz = 5.0
[[gps.outage]]
start = "hold_entry"
end = "hold_exit"
[containment]
hal_m = 40.0
[montecarlo]
navigator = "free_inertial"
[montecarlo.population.gyro.misalignment]
dist = "normal"
sigma = 1e-4
"""

# the flight stage's short case: the c172p in still air, half a minute to the fix, one cycle
SHORT_FLIGHT = {"name": "short", "hold": {"cycles": 1}, "approach": {"minutes_to_fix": 0.5}}

# ``--set`` items shortening scenarios/default.toml the same way, for a whole run
SHORT_RUN = ["hold.cycles=1", "approach.minutes_to_fix=0.5", 'name="short"']
