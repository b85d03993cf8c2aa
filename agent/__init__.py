"""One FLS: protocol, the sans-IO core and its techniques, the body, and the Zenoh node hosting one or many FLSs."""
