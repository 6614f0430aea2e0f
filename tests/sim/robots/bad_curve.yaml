# Refused: the white-wall curve must fall with distance.
ir:
  curve: [[0, 1500], [10, 1000], [20, 1100]]
