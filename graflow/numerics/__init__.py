import graflow.jit  # noqa: F401 - the kernel-source cache stamp, before any kernel exists
