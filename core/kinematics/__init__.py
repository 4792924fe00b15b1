"""The arm as built: the chain of parts as Pinocchio and coal models, the task prepared for
them, inverse kinematics (one design at a time, and batched over many chains with the
compiled LM kernel)."""
