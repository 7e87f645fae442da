"""Settings shared by the test modules."""

from hypothesis import settings

# Every property-based test draws the same examples on every run, so that a run's result
# depends on the code alone and a failure can be reproduced by running the test again.
# (derandomize implies no example database: nothing is written to .hypothesis/.)
settings.register_profile("deterministic", derandomize=True)
settings.load_profile("deterministic")
