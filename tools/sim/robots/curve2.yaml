# The hardware sheet's second response data set (section 3: nihakue sensor
# 1, day 30): 264 counts at 20 mm where the rnr-sdk table says 450, and a
# far-field floor near 36 instead of 80. The curve stops at 80 mm, where the
# data stop falling (90 and 100 mm read 36 and 40). The contact value is the
# default's 1529 scaled by 1020 / 1000 (both curves' 10 mm readings);
# UNCERTAIN, as the sheet's. Floors are drawn around the data's 36, so a
# sensor of gain 1 reads the data set itself.
name: curve2
ir:
  curve: [[0, 1560], [10, 1020], [20, 264], [30, 120], [40, 76], [50, 56], [60, 48],
          [70, 40], [80, 36]]
  curve_floor: 36
noise: {ir_floor_mean: 36}
