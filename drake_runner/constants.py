"""Physical constants shared by the model, the problem and the results (one definition each)."""

GRAVITY_M_S2 = 9.81   # magnitude of gravity (m/s²), along −z of the world frame: the plant's and every weight's
OUTPUT_RATE_HZ = 250.0   # a solution's samples per second (results, exports, the physics checks)
