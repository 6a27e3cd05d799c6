# Something the logger noticed that is not a measurement (a bus gap and its reconnect ...).
builtin_interfaces/Time stamp
string level                 # INFO, WARN or ERROR
string text                  # one line
