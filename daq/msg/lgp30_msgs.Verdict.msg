# Mobility verdicts over one logger window: the model's and the measurement's.
builtin_interfaces/Time stamp
float64 predicted_sinkage_m  # model sinkage [m]
float64 contact_pressure_pa  # wheel contact pressure [Pa]
float64 terrain_pressure_pa  # pressure the terrain bears [Pa]
bool sinkage_ok
bool clearance_ok
bool pressure_ok
bool slip_ok
string verdict               # the model's: mobile, at_risk, immobile or unknown
string measured_verdict      # the measurement's (daq.mobility): mobile, at_risk, immobile or unknown
bool agree                   # both the same known verdict
uint32 faults                # bit set of daq.records.FAULT_BITS
