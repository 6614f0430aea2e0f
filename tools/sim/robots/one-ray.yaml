# One ray per sensor, along its axis: a sensor that sees only straight
# ahead, so an oblique wall reads as far as its distance along the axis.
name: one-ray
ir: {rays: 1}
