# A narrower IR cone: 10 degrees against the model's 30 (Michel's
# simulator sums 3 narrow beams, hardware sheet section 1). Same 5 rays.
name: narrow-cone
ir: {cone_deg: 10}
