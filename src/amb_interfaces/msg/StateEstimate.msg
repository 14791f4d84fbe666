# Estimator output for one step.
std_msgs/Header header   # stamp = plant time of the sample this message belongs to
uint64 step                # sample index k of that sample; consumers match one step by it

string estimator          # which estimator produced this (e.g. ekf_saturation)
string[] state_names      # names of the entries of state, with units, e.g. "theta[rad]"
float64[] state           # estimated state, SI units as named
float64[] covariance      # error covariance P, row-major n*n (empty if the estimator has none)
float64[] innovation      # measurement residual y - g(x_prior), SI units of the measurements
float64 nis               # normalized innovation squared e^T S^-1 e (dimensionless; 0 if none)
