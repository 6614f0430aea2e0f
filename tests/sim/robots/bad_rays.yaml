# Refused: a sensor casts at least one ray.
ir: {rays: 0}
