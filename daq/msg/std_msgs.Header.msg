# Timestamp and coordinate frame of a message; for CAN frames frame_id is the bus channel.
builtin_interfaces/Time stamp
string frame_id
