"""B2, the avoider (Jetson Xavier NX, aarch64): certainty grid and numba VFH+ behind a ROUTER."""
