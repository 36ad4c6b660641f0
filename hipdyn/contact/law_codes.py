"""The integer codes and constants the compiled laws freeze into their kernels.

Apart from :mod:`hipdyn.contact.law_kernels` (numba) so that :mod:`hipdyn.contact.laws`,
whose registries the command line reads for its choices, imports without numba.
"""

FRICTION_NONE, FRICTION_STRIBECK, FRICTION_AMBROSIO, FRICTION_THRELFALL = 0, 1, 2, 3
FRICTION_LUBRICATED = 4

#: the Hamrock–Dowson film formula's constants (hipdyn.lubrication reads them from here)
FILM_COEFFICIENT, FILM_SPEED_EXPONENT, FILM_LOAD_EXPONENT = 2.8, 0.65, -0.21
