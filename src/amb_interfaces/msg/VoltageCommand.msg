# Commanded coil voltages (voltage-controlled amplifiers).
# step = the sensor step this command answers.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

float64[] voltage         # [V], one per coil
