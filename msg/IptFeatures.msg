# The inertial-proprioceptive-tactile spectra of the last `window` seconds (sterling/IptNodelet),
# computed by the same spectral window as the offline extraction.
Header header                # stamp: the time the window ends at (the newest sample at or before it)
float64 window               # s
string[] streams             # e.g. [imu, legs, feet]
bool[] present               # true when that stream's window is complete and fresh
string[] status              # ok, no_data, not_enough_history, stale, gap
uint32[] bins                # PSD bins per stream
uint32[] channels            # channels per stream
float32[] psd                # per stream bins x channels (row-major), concatenated; zeros when absent
