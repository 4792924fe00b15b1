"""The arm in time: TOPP-RA timing of joint paths, inverse dynamics and the torque checks
along them, the arm as a MuJoCo model and the simulated run."""
