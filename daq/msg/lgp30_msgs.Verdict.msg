# Mobility verdict over one logger window.
builtin_interfaces/Time stamp
float64 predicted_sinkage_m  # model sinkage [m]
float64 contact_pressure_pa  # wheel contact pressure [Pa]
float64 terrain_pressure_pa  # pressure the terrain bears [Pa]
bool sinkage_ok
bool clearance_ok
bool pressure_ok
bool slip_ok
string verdict               # mobile, at_risk, immobile or unknown
uint32 faults                # bit set of daq.records.FAULT_BITS
