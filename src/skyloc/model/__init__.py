"""skyloc.model: the error model of ch. 3 (errors, geometry, ranging, trilateration, antennas, gains, limits)."""
