"""Settings shared by the whole suite."""

from hypothesis import settings

# Hypothesis tests check values, not speed: a numba kernel compiled (or loaded from its cache)
# inside the first example, or a machine busy with other work, must not fail a test on
# hypothesis' default 200 ms deadline (seen: 383 ms for a cold Manning kernel, 0.03 ms warm).
settings.register_profile("graflow", deadline=None)
settings.load_profile("graflow")
