# Measured coil currents.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

float64[] current         # [A], one per coil, order as the rig config names the coils
