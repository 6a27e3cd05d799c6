# Measured and predicted traction over one logger window; NaN where the *_valid flag is false.
builtin_interfaces/Time stamp
float64 distance_m         # travelled distance from the radar [m]
float64 hub_torque_nm      # hub torque from the bridge [N m]
float64 tractive_force_n   # measured tractive force = torque / rolling radius [N]
bool force_valid
float64 slip               # slip fraction, 1 - v_true / v_theoretical [-]
bool slip_valid
float64 model_force_n      # terramechanics model's tractive force at the measured slip [N]
float64 residual_n         # measured minus model [N]
float64 variability_pct    # running variability in the papers' sense [%]
