"""The labeler's physics, built from the loaded MjModel: rigid-body dynamics (CasADi), the stance
coordinates with their ground reaction, and the contact (COP) limits."""
