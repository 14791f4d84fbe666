# Ground-truth plant state (simulation only), for estimator error in reports.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

string[] state_names      # names with units, e.g. "flux_1[Wb]"
float64[] state           # true state, SI units as named
