# Soil quantities identified from the windows so far (model/identify.py, Eq I1: F = T b(i / i_K)).
# Written at each refit; NaN where not identified.
builtin_interfaces/Time stamp
float64 traction_capacity_n        # T [N]
float64 traction_capacity_lo_n     # 95 % interval of T [N]
float64 traction_capacity_hi_n
float64 shear_slip_scale           # i_K = K_w / L_t [-]
float64 shear_slip_scale_lo        # 95 % interval of i_K [-]
float64 shear_slip_scale_hi
float64 variability_pct_fitted     # the papers' variability of the fitted curve [%]
uint32 windows_used
bool identified
