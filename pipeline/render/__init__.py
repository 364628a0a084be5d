"""Off-screen rendering with pyrender (OSMesa or EGL on CPU, EGL on GPU machines)."""
