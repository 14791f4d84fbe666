# Measured rotor displacement per axis.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

float64[] position        # [m], one per axis, order as the rig config names the axes
