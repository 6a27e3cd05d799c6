# Receive and decode counters of the logger since start.
builtin_interfaces/Time stamp
uint64 received
uint64 decoded
uint64 rejected_unknown_id
uint64 rejected_wrong_dlc
uint64 rejected_out_of_range
uint64 rejected_malformed
uint64 rejected_implausible_jump
uint64 lost
uint64 error_frames
uint64 queue_overflow
