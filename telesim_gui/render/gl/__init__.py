"""The twin's own OpenGL renderer (moderngl, EGL, no window, no Qt).

PyBullet's EGL plugin draws a 4096² shadow map into every frame, which on a CPU-only machine
costs more than the whole rest of the picture; this package draws the same PyBullet world,
read shape by shape, with simple lighting and meshes decimated to a triangle budget.
"""
