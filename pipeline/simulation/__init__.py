"""The simulated iCub, its keyboard, skin and eyes, in PyBullet (DESIGN.md §6)."""
