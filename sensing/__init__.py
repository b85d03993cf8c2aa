"""How one FLS sees another: sensor specs and error models, cameras, ArUco pose from images, rendering, calibration."""
