# Measured air-gap flux density (Hall sensors), where the rig has them.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

float64[] flux_density    # [T], one per sensor, order as the rig config names the sensors
