# Speeds over one logger window.
builtin_interfaces/Time stamp
float64 v_true_mps         # ground speed from the Doppler radar [m/s]
float64 v_theoretical_mps  # wheel speed times rolling radius [m/s]
float64 wheel_omega_radps  # wheel angular speed from the pickup [rad/s]
float64 k3gn_display       # K3GN panel meter reading, scaled by its decimal point
