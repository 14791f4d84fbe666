# Commanded coil currents (current-controlled amplifiers), bias included.
# step = the sensor step this command answers.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

float64[] current         # [A], one per coil
