# Wheels off the nominal: a 56 mm wheel base (AngusP's figure, hardware
# sheet section 1) where the firmware and khepd assume 53, 1/12 mm of travel
# per encoder pulse (Player's) where they assume 0.08 mm (4 % further per
# pulse), and three times the default random slip (9 mm per sqrt(m)).
# The per-run draws of wheel base and scale stay on top.
name: sloppy
robot: {wheel_base: 0.056, mm_per_pulse: 0.08333}
noise: {slip: 0.009}
