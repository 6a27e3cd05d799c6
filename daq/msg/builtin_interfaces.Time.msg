# Time in seconds and nanoseconds since the epoch of the recording's clock.
int32 sec
uint32 nanosec
