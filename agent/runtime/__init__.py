"""The one runtime of FLS cores (kernel.py), its in-process bus (bus.py) and flight logs (flight_log.py)."""
